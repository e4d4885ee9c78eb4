; fp24_harness.asm - test and benchmark harness for fp24.asm (assembled in front of it).
; The host fills a table of 9-byte records [x(3), y(3), z(3)] and sets HCNT, HPTR, HOP; a call to HLOOP
; runs routine HOP on every record: HL -> x, DE -> y, BC -> z, A = first byte of y (FSCALE's power).
        ORG     0
HLOOP:  LHLD    HCNT
        MOV     A,H
        ORA     L
        RZ                      ; all records done: back to the host
        DCX     H
        SHLD    HCNT
        LXI     H,HLOOP
        PUSH    H               ; the routine returns to HLOOP
        LHLD    HOP
        PUSH    H               ; RET below enters the routine
        LHLD    HPTR
        PUSH    H
        LXI     D,9
        DAD     D
        SHLD    HPTR
        POP     H
        MOV     A,L
        ADI     6
        MOV     C,A
        MOV     A,H
        ACI     0
        MOV     B,A
        MOV     A,L
        ADI     3
        MOV     E,A
        MOV     A,H
        ACI     0
        MOV     D,A
        LDAX    D
        RET
; Adapters to the record layout for the routines whose operands are not all 3-byte floats.
TFLT:   MOV     A,M             ; word at x, little endian
        INX     H
        MOV     H,M
        MOV     L,A
        JMP     FFLOAT
TINT:   PUSH    B               ; word to z, little endian
        CALL    FINTEG
        POP     B
        MOV     A,L
        STAX    B
        INX     B
        MOV     A,H
        STAX    B
        RET
TCMP:   PUSH    B
        CALL    FCMP
        POP     B
        STAX    B
        RET
TSGN:   PUSH    B
        CALL    FSGN
        POP     B
        STAX    B
        RET
HCNT    EQU     8010H
HPTR    EQU     8012H
HOP     EQU     8014H
