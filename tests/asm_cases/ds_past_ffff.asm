        ORG     0FFF0H
        DS      20H
LATE:   NOP                     ; at 10010H
        END
;==== expected
error: {file}:3: code runs past FFFFH (to 10010H)
