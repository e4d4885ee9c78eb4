; gain_computer.asm - the second 8080: solves the steady-state Riccati equation and posts the gains
; (issue 21; docs/gains.md section 8, memory and port map in docs/controller.md "The gain computer").
;
; Assembled as [gain_computer_equ.asm, gain_computer.asm, fp24.asm, gain_computer_tables.asm] by
; controller_fmu/build/gain_computer_rom.py. The numerics are not written here: the tables file holds a
; generated program of fp24 operations (design/fp24_riccati.py; 7-byte ops: opcode, d, a, b) that INTERP
; runs, and the reset image of its cells (constants from the vehicle file, K at reset).
;
; Reset: copy the cell image to RAM, then solve for the inputs on the ports. Main loop: read and clamp the
; inputs (speed, c1, c2, iw1, iw2: the words the control CPU reads); if they are the ones of the last
; solution, EI / HLT until the host's RST 7 (a new sample); else set BUSY, run the program, copy the 8
; posted gains into the idle bank of the shared window and then advance SEQ (its low bit names the bank
; that holds the newest set; one byte, so the control CPU never sees half a set), clear BUSY, and
; EI / HLT at POSTED until the next sample.

        ORG     0
        JMP     START
        ORG     0038H           ; RST 7: wake up from HLT (a new sample); continue after the HLT
        RET

        ORG     0040H
; ---- RAM (fp24 scratch FPRAM 8000H-8005H) -------------------------------------------------------------
FDQ     EQU     8008H           ; FDIV: 24-bit quotient
OPPC    EQU     800CH           ; INTERP: address of the next op
OPD     EQU     800EH           ; the current op's d, a, b words
OPA     EQU     8010H
OPB     EQU     8012H
FTMP    EQU     8014H           ; MADD / MSUB: the product
PVBEST  EQU     8018H           ; PIVOT: the largest candidate so far, the one under test, rows left
PVCUR   EQU     801AH
PVCNT   EQU     801CH
NEWIN   EQU     8020H           ; clamped inputs: speed, c1, c2 words, iw1, iw2 bytes
LASTIN  EQU     8028H           ; the inputs of the last solution
INSIZE  EQU     8

START:  LXI     SP,0FF00H
        LXI     H,INITIMG       ; the cells' reset image: constants and K
        LXI     D,INITST
        LXI     B,INITLEN
        CALL    COPY
        LXI     H,LASTIN        ; no last solution: FFH never matches a clamped iw byte
        MVI     B,INSIZE
RST1:   MVI     M,0FFH
        INX     H
        DCR     B
        JNZ     RST1

MAIN:   CALL    READIN
        LXI     H,NEWIN         ; the same inputs as the last solution?
        LXI     D,LASTIN
        MVI     B,INSIZE
MCMP:   LDAX    D
        CMP     M
        JNZ     MSOLVE
        INX     H
        INX     D
        DCR     B
        JNZ     MCMP
IDLE:   EI
        HLT
        JMP     MAIN

MSOLVE: LXI     H,NEWIN
        LXI     D,LASTIN
        LXI     B,INSIZE
        CALL    COPY
        MVI     A,1
        STA     WBUSY
        CALL    SETIN
        CALL    INTERP
        LDA     WSEQ            ; post into the bank the newest set is not in
        INR     A
        ANI     1
        LXI     D,WBANK0
        JZ      MPOST
        LXI     D,WBANK1
MPOST:  LXI     H,POST
        LXI     B,24
        CALL    COPY
        LXI     H,WSEQ          ; then one byte names it
        INR     M
        MVI     A,1             ; and the window holds a set from now on
        STA     WVALID
        XRA     A
        STA     WBUSY
POSTED: EI                      ; posted: wait for the next sample, then look at the inputs again
        HLT
        JMP     MAIN

; COPY: BC bytes from (HL) to (DE).
COPY:   MOV     A,B
        ORA     C
        RZ
        MOV     A,M
        STAX    D
        INX     H
        INX     D
        DCX     B
        JMP     COPY

; READIN: the five input words, clamped as the control CPU clamps them, into NEWIN.
READIN: IN      PSPEED
        MOV     L,A
        IN      PSPEED+1
        MOV     H,A
        LXI     D,SPDMIN
        LXI     B,SPDMAX
        CALL    CLAMP
        SHLD    NEWIN
        IN      PC1
        MOV     L,A
        IN      PC1+1
        MOV     H,A
        LXI     D,CWMIN
        LXI     B,CWMAX
        CALL    CLAMP
        SHLD    NEWIN+2
        IN      PC2
        MOV     L,A
        IN      PC2+1
        MOV     H,A
        LXI     D,CWMIN
        LXI     B,CWMAX
        CALL    CLAMP
        SHLD    NEWIN+4
        IN      PIW1
        MOV     L,A
        IN      PIW1+1
        MOV     H,A
        LXI     D,IWLO
        LXI     B,IWHI
        CALL    CLAMP
        MOV     A,L
        STA     NEWIN+6
        IN      PIW2
        MOV     L,A
        IN      PIW2+1
        MOV     H,A
        LXI     D,IWLO
        LXI     B,IWHI
        CALL    CLAMP
        MOV     A,L
        STA     NEWIN+7
        RET

; CLAMP: HL <- min(max(HL, DE), BC), unsigned (offset binary words).
CLAMP:  MOV     A,L
        SUB     E
        MOV     A,H
        SBB     D
        JNC     CLAMP1
        XCHG
        RET
CLAMP1: MOV     A,C
        SUB     L
        MOV     A,B
        SBB     H
        RNC
        MOV     H,B
        MOV     L,C
        RET

; SETIN: the program's input cells: speed, c1, c2 in counts (exact), w1 and w2 from their tables.
SETIN:  LHLD    NEWIN
        LXI     B,CSPEED
        CALL    FFLOAT
        LHLD    NEWIN+2
        LXI     B,CC1
        CALL    FFLOAT
        LHLD    NEWIN+4
        LXI     B,CC2
        CALL    FFLOAT
        LDA     NEWIN+6
        LXI     H,W1TAB-3
        LXI     D,CW1
        CALL    PICK
        LDA     NEWIN+7
        LXI     H,W2TAB-3
        LXI     D,CW2
; PICK: copy entry A (1-based) of the fp24 table at HL + 3 to (DE).
PICK:   LXI     B,3
PICK1:  DAD     B
        DCR     A
        JNZ     PICK1
        JMP     COPY

; ---- the interpreter ---------------------------------------------------------------------------------------
INTERP: LXI     H,PROG
IFETCH: MOV     A,M             ; opcode, then d, a, b
        INX     H
        MOV     E,M
        INX     H
        MOV     D,M
        INX     H
        XCHG
        SHLD    OPD
        XCHG
        MOV     E,M
        INX     H
        MOV     D,M
        INX     H
        XCHG
        SHLD    OPA
        XCHG
        MOV     E,M
        INX     H
        MOV     D,M
        INX     H
        XCHG
        SHLD    OPB
        XCHG
        SHLD    OPPC
        ORA     A
        RZ                      ; END
        ADD     A
        MOV     E,A
        MVI     D,0
        LXI     H,OPTAB-2
        DAD     D
        MOV     E,M
        INX     H
        MOV     D,M
        XCHG
        PCHL
INEXT:  LHLD    OPPC
        JMP     IFETCH

OPTAB:  DW      HADD, HSUB, HMUL, HDIV, HMADD, HMSUB, HMOV, HNEG, HPIVOT, HSETB, HDJNZ, HJCONV, HJNPOS

; LOAD3: BC = d, DE = b, HL = a.
LOAD3:  LHLD    OPD
        MOV     B,H
        MOV     C,L
        LHLD    OPB
        XCHG
        LHLD    OPA
        RET

HADD:   CALL    LOAD3
        CALL    FADD
        JMP     INEXT
HSUB:   CALL    LOAD3
        CALL    FSUB
        JMP     INEXT
HMUL:   CALL    LOAD3
        CALL    FMUL
        JMP     INEXT
HDIV:   CALL    LOAD3
        CALL    FDIV
        JMP     INEXT
HMADD:  CALL    LOAD3
        LXI     B,FTMP
        CALL    FMUL
        LHLD    OPD
        MOV     B,H
        MOV     C,L
        LXI     D,FTMP
        CALL    FADD
        JMP     INEXT
HMSUB:  CALL    LOAD3
        LXI     B,FTMP
        CALL    FMUL
        LHLD    OPD
        MOV     B,H
        MOV     C,L
        LXI     D,FTMP
        CALL    FSUB
        JMP     INEXT
HMOV:   LHLD    OPD
        XCHG
        LHLD    OPA
        MOV     A,M
        STAX    D
        INX     H
        INX     D
        MOV     A,M
        STAX    D
        INX     H
        INX     D
        MOV     A,M
        STAX    D
        JMP     INEXT
HNEG:   LHLD    OPD
        MOV     B,H
        MOV     C,L
        LHLD    OPA
        CALL    FNEG
        JMP     INEXT
HSETB:  LDA     OPA
        LHLD    OPD
        MOV     M,A
        JMP     INEXT
HDJNZ:  LHLD    OPD
        DCR     M
        JZ      INEXT
        LHLD    OPA
        LXI     D,PROG
        DAD     D
        JMP     IFETCH

; JNPOS: continue at program start + b if (d) <= 0.
HJNPOS: LHLD    OPD
        CALL    FSGN
        DCR     A
        JZ      INEXT           ; positive: the next op
        LHLD    OPB
        LXI     D,PROG
        DAD     D
        JMP     IFETCH

; JCONV: continue at program start + b if every correction (NUNK cells from d, NSTRIDE bytes apart) has
; an exponent more than NKTOL below its K cell's (NUNK cells from a, 3 apart): |dK| < 2^-NKTOL |K|.
HJCONV: LHLD    OPD
        XCHG                    ; DE -> correction
        LHLD    OPA             ; HL -> K
        MVI     B,NUNK
JCV1:   PUSH    H
        PUSH    D
        INX     H
        INX     H
        MOV     A,M
        ANI     7FH
        MOV     C,A             ; e(K)
        XCHG
        INX     H
        INX     H
        MOV     A,M
        ANI     7FH
        ADI     NKTOL           ; e(dK) + NKTOL, at most 127 + NKTOL
        CMP     C
        POP     D
        POP     H
        JNC     INEXT           ; not below: not converged, the next op
        INX     H
        INX     H
        INX     H
        XCHG
        PUSH    B
        LXI     B,NSTRIDE
        DAD     B
        POP     B
        XCHG
        DCR     B
        JNZ     JCV1
        LHLD    OPB             ; converged: leave the loop
        LXI     D,PROG
        DAD     D
        JMP     IFETCH

; PIVOT: of the cells d, d + b, d + 2b, ... (a low byte of them) find the first of largest magnitude
; (compared as exponent, mantissa high, mantissa low) and swap its row with d's (a high byte bytes).
HPIVOT: LHLD    OPD
        SHLD    PVBEST
        SHLD    PVCUR
        LDA     OPA
        STA     PVCNT
PVLOOP: LDA     PVCNT
        DCR     A
        JZ      PVSWAP
        STA     PVCNT
        LHLD    PVCUR
        XCHG
        LHLD    OPB
        DAD     D
        SHLD    PVCUR
        XCHG                    ; DE = candidate
        LHLD    PVBEST          ; HL = best so far
        INX     H
        INX     H
        INX     D
        INX     D
        LDAX    D
        ANI     7FH
        MOV     C,A
        MOV     A,M
        ANI     7FH
        CMP     C
        JC      PVNEW           ; best exponent < candidate's
        JNZ     PVLOOP
        DCX     H
        DCX     H
        DCX     D
        DCX     D
        LDAX    D
        MOV     C,A
        MOV     A,M
        CMP     C
        JC      PVNEW
        JNZ     PVLOOP
        INX     H
        INX     D
        LDAX    D
        MOV     C,A
        MOV     A,M
        CMP     C
        JNC     PVLOOP          ; equal or smaller: the first one stays
PVNEW:  LHLD    PVCUR
        SHLD    PVBEST
        JMP     PVLOOP
PVSWAP: LHLD    PVBEST
        XCHG
        LHLD    OPD
        MOV     A,L
        CMP     E
        JNZ     PVS1
        MOV     A,H
        CMP     D
        JZ      INEXT           ; the pivot is in place
PVS1:   LDA     OPA+1
        MOV     B,A
PVS2:   MOV     C,M
        LDAX    D
        MOV     M,A
        MOV     A,C
        STAX    D
        INX     H
        INX     D
        DCR     B
        JNZ     PVS2
        JMP     INEXT

; ---- FDIV: (BC) <- (HL) / (DE), the model is controller_fmu/fp24.py fdiv -----------------------------------
; Restoring division of the mantissas: 17 quotient bits of Mx * 2^16 / My (Mx >= My) or Mx * 2^17 / My,
; the 17th bit as the guard of FRND (floored quotient: round half away from zero = correctly rounded).
; x / 0 saturates with the sign of x; 0 / y = 0.
FDIV:   PUSH    B               ; result pointer for FRND / FSTZ / FPK2
        MOV     B,M
        INX     H
        MOV     C,M
        INX     H
        MOV     A,M
        STA     XRAW
        XCHG
        MOV     D,M
        INX     H
        MOV     E,M
        INX     H
        MOV     A,M
        STA     YRAW
        MOV     H,B
        MOV     L,C             ; HL = Mx, DE = My
        MOV     A,H
        ORA     A
        JZ      FSTZ
        LDA     XRAW
        ANI     80H
        STA     RSIGN
        MOV     A,D
        ORA     A
        JZ      FDINF
        LDA     YRAW
        ANI     80H
        MOV     B,A
        LDA     RSIGN
        XRA     B
        STA     RSIGN
        MOV     A,L             ; carry: Mx < My
        SUB     E
        MOV     A,H
        SBB     D
        MVI     B,64
        JC      FD1
        INR     B               ; Mx >= My: Mx / My in [1, 2), one more in the exponent
FD1:    LDA     XRAW
        ANI     7FH
        ADD     B               ; ex + 64 (+1) <= 192
        MOV     B,A
        LDA     YRAW
        ANI     7FH
        MOV     C,A
        MOV     A,B
        SUB     C
        JC      FSTZ            ; exponent below 0: underflow
        CPI     80H
        JC      FD2
        MVI     A,80H           ; 128 and above: FRND saturates
FD2:    STA     REXP
        MVI     B,0             ; r = Mx (Mx >= My) or 2 Mx; B = bit 16 of r
        MOV     A,L
        SUB     E
        MOV     A,H
        SBB     D
        JNC     FD3
        DAD     H
        MVI     B,1
FD3:    XRA     A
        STA     FDQ
        STA     FDQ+1
        STA     FDQ+2
        MVI     C,17
FDL:    MOV     A,B             ; r >= My ?
        ORA     A
        JNZ     FDS
        MOV     A,L
        SUB     E
        MOV     A,H
        SBB     D
        JC      FDZ
FDS:    MOV     A,L             ; r <- r - My (< 2^16), quotient bit 1
        SUB     E
        MOV     L,A
        MOV     A,H
        SBB     D
        MOV     H,A
        MVI     B,0
        STC
        JMP     FDQS
FDZ:    CMC                     ; quotient bit 0
FDQS:   LDA     FDQ
        RAL
        STA     FDQ
        LDA     FDQ+1
        RAL
        STA     FDQ+1
        LDA     FDQ+2
        RAL
        STA     FDQ+2
        DAD     H               ; r <- 2 r
        MVI     A,0
        RAL
        MOV     B,A
        DCR     C
        JNZ     FDL
        LDA     FDQ+2           ; H:L = quotient >> 1, C = its last bit as the guard byte
        RAR
        LDA     FDQ+1
        RAR
        MOV     H,A
        LDA     FDQ
        RAR
        MOV     L,A
        MVI     A,0
        RAR
        MOV     C,A
        LDA     REXP
        MOV     B,A
        JMP     FRND
FDINF:  LXI     H,0FFFFH        ; x / 0: the largest magnitude, the sign of x (RSIGN)
        MVI     B,7FH
        JMP     FPK2

        END
