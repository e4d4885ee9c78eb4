; heading.asm - the heading autopilot on the rudder (docs/controller.md "Heading autopilot"; design docs/gains.md 8)
;
; Assembled after fp24.asm into every ROM. PASS calls AUXLAW when a switch bit of the heading autopilot or
; the trim loop is set, or was set in the last pass (AUXPREV): with both off and off before, the pass runs
; only its switch test and every depth/pitch result stays as it was.
;
; The heading words are binary angles (channels.HEADING: 65536 counts per turn, wrapping), so the error
; psi - psi_ordered as a 16-bit difference is already wrapped to -180..+180 deg. One pass:
;   1. push the heading into its 5-sample history (refilled with this sample after the law was off);
;   2. E = psi - psi_ordered (16-bit, wrapped), cut to +-HLIM counts (always on), FLT24;
;   3. rate: RATE's 5-point derivative on the history relative to its newest sample (y_k - y_4, exact as
;      16-bit differences across the 0/360 deg seam; the weights sum to 0, so S is unchanged);
;   4. rudder D/A = FINTEG(G_psi E + G_r R), the gains of row IU at HGAINS + 6 (IU - 1); saturation flag.
; Sway v is not measured: the law is the LQR's output-feedback part on r and psi (docs/gains.md 8).
HISTH   EQU     80C0H           ; heading history: 5 signed words (counts), oldest first
HREL    EQU     80CAH           ; the history minus its newest sample (5 words), RATE's input
HNSAMP  EQU     80D4H           ; 0: the next heading sample refills the history
AUXPREV EQU     80D5H           ; the switch bits (SWHDG, SWTRIM) of the last pass that ran AUXLAW, else 0
HEV     EQU     80D6H           ; heading error E (fp24, counts)
HRV     EQU     80D9H           ; heading rate R (fp24, counts/s)
HSUM    EQU     80DCH           ; G_psi E, then the sum (fp24)
HPROD   EQU     80DFH           ; G_r R (fp24)
DACR    EQU     80E2H           ; rudder D/A word

; ---- AUXLAW: the heading autopilot and the trim loop, each by its switch bit ------------------------------
AUXLAW: LDA     SWB
        ANI     SWHDG
        JZ      AUXH0
        CALL    HEADING
        JMP     AUXT
AUXH0:  STA     HNSAMP          ; off: the history restarts when it is switched on again
        LXI     H,ZEROW         ; the rudder order goes to 0 (8000H)
        CALL    OUTRUD
AUXT:   LDA     SWB
        ANI     SWTRIM
        CZ      TRIMOFF         ; off: pumps stopped, filters cleared (trim.asm)
        LDA     SWB
        ANI     SWTRIM
        CNZ     TRIM
        LDA     SWB
        ANI     SWHDG+SWTRIM
        STA     AUXPREV
        RET

; ---- HEADING: one pass of the heading law --------------------------------------------------------------------
HEADING:
        IN      PHDG
        MOV     L,A
        IN      PHDG+1
        XRI     80H
        MOV     H,A             ; HL = heading counts (signed)
        LXI     D,HISTH
        LDA     HNSAMP
        ORA     A
        JNZ     HD1
        CALL    PFILL
        MVI     A,1
        STA     HNSAMP
        JMP     HD2
HD1:    CALL    PUSHN
HD2:    LHLD    HISTH+8         ; 2. error, wrapped by the 16-bit difference
        XCHG                    ; DE = heading
        IN      PHORD
        MOV     L,A
        IN      PHORD+1
        XRI     80H
        MOV     H,A             ; HL = ordered heading
        MOV     A,E
        SUB     L
        STA     ACC
        MOV     A,D
        SBB     H
        STA     ACC+1
        RAL
        SBB     A               ; sign extension of the 16-bit difference
        STA     ACC+2
        LXI     H,HLIM
        LXI     D,FHEADINGLIMITED
        CALL    LIMITA
        LXI     B,HEV
        CALL    FLT24
        LXI     H,HISTH         ; 3. HREL_k = HISTH_k - HISTH_4
        LXI     D,HREL
        MVI     B,NHIST
HR1:    PUSH    B
        LDA     HISTH+8
        MOV     C,A
        LDA     HISTH+9
        MOV     B,A             ; BC = newest sample
        MOV     A,M
        SUB     C
        STAX    D
        INX     H
        INX     D
        MOV     A,M
        SBB     B
        STAX    D
        INX     H
        INX     D
        POP     B
        DCR     B
        JNZ     HR1
        LXI     H,HREL
        LXI     B,HRV
        CALL    HRATE
        LDA     IUV             ; 4. gains of row IU: HGAINS + 6 (IU - 1)
        DCR     A
        MOV     L,A
        MVI     H,0
        DAD     H
        MOV     D,H
        MOV     E,L
        DAD     H
        DAD     D               ; 6 (IU - 1)
        LXI     D,HGAINS
        DAD     D
        PUSH    H
        XCHG                    ; DE -> G_psi
        LXI     H,HEV
        LXI     B,HSUM
        CALL    FMUL
        POP     H
        LXI     D,3
        DAD     D
        XCHG                    ; DE -> G_r
        LXI     H,HRV
        LXI     B,HPROD
        CALL    FMUL
        LXI     H,HSUM
        LXI     D,HPROD
        LXI     B,HSUM
        CALL    FADD
        LXI     H,HSUM
        CALL    FINTEG          ; HL = rudder D/A word
        CALL    OUTRUD
        LXI     D,FRUDDERSATURATED
        JMP     SATCHK

; ---- OUTRUD: the rudder D/A word HL to DACR and its port ------------------------------------------------------
OUTRUD: SHLD    DACR
        MOV     A,L
        OUT     PRUDDER
        MOV     A,H
        OUT     PRUDDER+1
        RET

; ---- HRATE: RATE (5-point derivative) from its entry past the Kalman ROM's patch (JMP KRATE over RATE's first
; three bytes): the heading keeps the 5-point estimator in every ROM. HL = history, BC = destination.
HRATE:  PUSH    B
        LXI     D,UV
        JMP     RATEU

ZEROW   EQU     8000H           ; the D/A word of 0
