        ORG     0
START:  NOP
        END     START
; MACRO-80 ignores everything below END: none of it is assembled or checked
        MVI     A,300
        MACRO
GARBAGE here
LATER:  DB      1
;==== expected
0000: 00
START=0000
