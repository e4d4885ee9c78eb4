; Labels, EQU, ORG, DB/DW/DS, LABEL+3, HIGH/LOW, $ and the T-state listing.
BASE    EQU     8000H
        ORG     0
START:  LXI     SP,0FF00H       ; 0000
        LXI     H,TABLE+3       ; 0003
        MVI     A,LOW (BASE+1234H) ; 0006
        MVI     B,HIGH BASE     ; 0008
        MVI     C,-1            ; 000A
        CPI     'A'             ; 000C
HERE:   JMP     $               ; 000E
        DB      HIGH TABLE, LOW (TABLE+1), 'OK', 'A'+80H
        DW      TABLE, BASE+1
        DS      2
TABLE:  DB      1,2,3,4
        END
;==== expected
0000: 31 00 FF 21 1F 00 3E 34 06 80 0E FF FE 41 C3 0E
0010: 00 00 1D 4F 4B C1 1C 00 01 80 00 00 01 02 03 04
BASE=8000 HERE=000E START=0000 TABLE=001C
