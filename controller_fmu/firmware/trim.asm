; trim.asm - the trim loop: pumps ballast to take the steady load off the planes (docs/controller.md "Trim loop")
;
; Assembled after heading.asm into every ROM; AUXLAW (heading.asm) calls TRIM when the switch bit SWTRIM is
; set, TRIMOFF when it is not. Per pass, from this pass's plane D/A words ds, db (counts):
;   L = CL_s ds + CL_b db     the planes' heave force as an equivalent plane angle (counts), + = lifting
;   M = CM_s ds + CM_b db     their pitch moment as an equivalent angle (counts), + = bow up
;   mL <- mL + a (L - mL), mM likewise      first-order low-pass, a = h / T_f (T_f: design/trim.py)
;   order = K_IU sign(m) max(|m| - DB, 0)   dead band DB, K_IU < 0 (lifting planes pump water out,
;                                           bow-up planes move water aft), scaled with the speed
;                                           squared as the planes' lift: the loop's time constant is
;                                           the same at every speed
;   ballast pump D/A = FINTEG(order of mL), trim pump D/A = FINTEG(order of mM) (saturating: full flow)
; Constants (design/trim.py, from the vehicle file's plane coefficients): TCL (CL_s, CL_b), TCM (CM_s,
; CM_b), TALPHA (a), TDEAD (DB), TKIU (K_IU for IU = 1..18).
TDS     EQU     80E4H           ; stern D/A counts (fp24)
TDB     EQU     80E7H           ; bow D/A counts (fp24)
TX      EQU     80EAH           ; scratch (fp24)
TY      EQU     80EDH           ; scratch (fp24)
TML     EQU     80F0H           ; filtered force mL (fp24, counts)
TMM     EQU     80F3H           ; filtered moment mM (fp24, counts)
TCP     EQU     80F6H           ; pointer to this channel's constants
TMP2    EQU     80F8H           ; pointer to this channel's filter state
DACT    EQU     80FAH           ; trim pump D/A word
DACBL   EQU     80FCH           ; auxiliary tank (ballast) pump D/A word

; ---- TRIM: one pass of the trim loop ------------------------------------------------------------------------
TRIM:   LHLD    DACS
        LXI     B,TDS
        CALL    WFLT
        LHLD    DACB
        LXI     B,TDB
        CALL    WFLT
        LXI     H,TCL
        LXI     D,TML
        CALL    TCHAN
        CALL    OUTBAL
        LXI     D,FBALLASTSATURATED
        CALL    SATCHK
        LXI     H,TCM
        LXI     D,TMM
        CALL    TCHAN
        CALL    OUTTRM
        LXI     D,FTRIMSATURATED
        JMP     SATCHK

; ---- TRIMOFF: both pumps stopped, the filters restart from 0 when the loop is switched on again ---------------
TRIMOFF:
        XRA     A
        LXI     H,TML
        MVI     B,6
TO1:    MOV     M,A
        INX     H
        DCR     B
        JNZ     TO1
        LXI     H,ZEROW
        CALL    OUTBAL
        LXI     H,ZEROW
        JMP     OUTTRM

; ---- WFLT: (BC) <- the offset-binary D/A word HL as signed counts in fp24 -------------------------------------
WFLT:   MOV     A,L
        STA     ACC
        MOV     A,H
        XRI     80H
        STA     ACC+1
        RAL
        SBB     A
        STA     ACC+2
        JMP     FLT24

; ---- TCHAN: HL <- the pump D/A word of one channel; HL -> its constants (C_s, C_b), DE -> its filter state -----
TCHAN:  SHLD    TCP
        XCHG
        SHLD    TMP2
        LHLD    TCP
        XCHG
        LXI     H,TDS
        LXI     B,TX
        CALL    FMUL            ; TX = C_s ds
        LHLD    TCP
        LXI     D,3
        DAD     D
        XCHG
        LXI     H,TDB
        LXI     B,TY
        CALL    FMUL            ; TY = C_b db
        LXI     H,TX
        LXI     D,TY
        LXI     B,TX
        CALL    FADD            ; TX = L (or M)
        LHLD    TMP2
        XCHG
        LXI     H,TX
        LXI     B,TX
        CALL    FSUB            ; TX = L - m
        LXI     H,TX
        LXI     D,TALPHA
        LXI     B,TX
        CALL    FMUL            ; TX = a (L - m)
        LHLD    TMP2
        MOV     B,H
        MOV     C,L
        XCHG
        LXI     H,TX
        CALL    FADD            ; m = m + a (L - m)
        LHLD    TMP2            ; TX = |m|
        MOV     A,M
        STA     TX
        INX     H
        MOV     A,M
        STA     TX+1
        INX     H
        MOV     A,M
        ANI     7FH
        STA     TX+2
        LXI     H,TX
        LXI     D,TDEAD
        LXI     B,TX
        CALL    FSUB            ; TX = |m| - DB
        LDA     TX
        ORA     A
        JZ      TCZ             ; |m| = DB
        LDA     TX+2
        ORA     A
        JM      TCZ             ; inside the dead band
        LHLD    TMP2            ; the sign of m onto TX
        INX     H
        INX     H
        MOV     A,M
        ANI     80H
        MOV     B,A
        LDA     TX+2
        ORA     B
        STA     TX+2
        LDA     IUV             ; DE -> K_IU at TKIU + 3 (IU - 1)
        DCR     A
        MOV     L,A
        MVI     H,0
        MOV     D,H
        MOV     E,L
        DAD     H
        DAD     D
        LXI     D,TKIU
        DAD     D
        XCHG
        LXI     H,TX
        LXI     B,TX
        CALL    FMUL            ; TX = K_IU sign(m) (|m| - DB)
        LXI     H,TX
        JMP     FINTEG
TCZ:    LXI     H,ZEROW
        RET

; ---- OUTBAL, OUTTRM: a pump D/A word HL to its RAM copy and port ----------------------------------------------
OUTBAL: SHLD    DACBL
        MOV     A,L
        OUT     PBALP
        MOV     A,H
        OUT     PBALP+1
        RET
OUTTRM: SHLD    DACT
        MOV     A,L
        OUT     PTRIMP
        MOV     A,H
        OUT     PTRIMP+1
        RET
