        ORG     0FFFEH
        LXI     H,1234H         ; its third byte would be at 10000H
        NOP
        END
;==== expected
error: {file}:2: code runs past FFFFH (to 10000H)
