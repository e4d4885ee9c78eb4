; kalman.asm - the second rate estimator: a steady-state Kalman (alpha-beta) filter per channel (against the plane chatter of the 5-point derivative)
;
; Assembled only into the Kalman ROMs, as [controller_equ.asm, controller.asm, fp24.asm, kalman.asm,
; controller_tables.asm]: the 5-point ROMs are built without it and stay byte for byte as before. The last
; lines put JMP KRATE over the first bytes of RATE, so the pass's two CALL RATE run the filter instead (the
; rest of RATE is dead code here). Design and formulas: controller_fmu/design/kalman.py, docs/controller.md.
;
; KRATE: (BC) <- the filtered rate (counts/s) of the channel whose history is at HL (HISTZ or HISTT). The
; filtered value is kept relative to the newest sample, x = y + R, and the rate as P = h * rate (counts per
; sample), so that in the innovation e = (d - P) - R the difference d - P is exact in fp24 whenever P is
; within a factor 2 of d (Sterbenz), as when the filter tracks: the roundings are not amplified by the gains (x itself, up to 2^15 counts, would have
; a 16-bit mantissa's 0.5-count steps). State per channel, fp24, in the RAM reset clears (R = P = 0 is the
; first sample's state: its history repeats y, so d = 0):
;   KBLK+0  R   filtered value minus the newest sample (counts)
;   KBLK+3  P   h * filtered rate (counts)
; One pass, with d = y - y_prev exact from the history (integer difference):
;   e = (d - P) - R (innovation: y - (x + h rate));  R <- (alpha - 1) e;  P <- P + beta e;
;   (BC) <- (70 P) * K = P / h, with K = 1/(70 h) in RAM as for RATE and 70 exact in fp24
; T-states in the comments are the data-sheet counts; the fp24 calls vary with their operands (listing).
KBLK    EQU     8090H           ; depth block (HISTZ + 70H); the pitch block at HISTT + 70H = 809AH
KD      EQU     80A8H           ; d = y - y_prev as fp24, then d - P
KE      EQU     80ABH           ; innovation e
KT      EQU     80AEH           ; product scratch
KGP     EQU     80B1H           ; pointer to this channel's gains (alpha - 1, beta)
KBP     EQU     80B3H           ; pointer to this channel's state block

KRATE:  PUSH    B               ; 11  the rate's destination, for the last multiply
        LXI     D,KGZ           ; 10  depth gains
        MOV     A,L             ; 5
        CPI     LOW HISTZ       ; 7   the two histories differ in the low byte
        JZ      KR1             ; 10
        LXI     D,KGT           ; 10  pitch gains
KR1:    XCHG                    ; 4
        SHLD    KGP             ; 16
        LXI     H,KBLK-HISTZ    ; 10  block = history base + 70H
        DAD     D               ; 10
        SHLD    KBP             ; 16
        XCHG                    ; 4   HL = history base
        LXI     D,2*(NHIST-2)   ; 10
        DAD     D               ; 10  HL -> previous sample
        MOV     C,M             ; 7
        INX     H               ; 5
        MOV     B,M             ; 7   BC = y_prev
        INX     H               ; 5
        MOV     E,M             ; 7
        INX     H               ; 5
        MOV     D,M             ; 7   DE = y
        MOV     H,B             ; 5
        MOV     L,C             ; 5
        CALL    SUB24           ; 17  ACC = y - y_prev (24 bits, exact)
        LXI     B,KD            ; 10
        CALL    FLT24           ; 17  KD = d, exact (|d| < 2^16 fits the mantissa)
        LHLD    KBP             ; 16  KD = d - P
        LXI     D,3             ; 10
        DAD     D               ; 10
        XCHG                    ; 4   DE -> P
        LXI     H,KD            ; 10
        LXI     B,KD            ; 10
        CALL    FSUB            ; 17
        LHLD    KBP             ; 16  KE = d - P - R
        XCHG                    ; 4
        LXI     H,KD            ; 10
        LXI     B,KE            ; 10
        CALL    FSUB            ; 17
        LHLD    KGP             ; 16  R = (alpha - 1) e
        XCHG                    ; 4
        LHLD    KBP             ; 16
        MOV     B,H             ; 5
        MOV     C,L             ; 5
        LXI     H,KE            ; 10
        CALL    FMUL            ; 17
        LHLD    KGP             ; 16  KT = beta e
        LXI     D,3             ; 10
        DAD     D               ; 10
        XCHG                    ; 4
        LXI     H,KE            ; 10
        LXI     B,KT            ; 10
        CALL    FMUL            ; 17
        LHLD    KBP             ; 16  P = P + KT
        LXI     D,3             ; 10
        DAD     D               ; 10
        MOV     B,H             ; 5
        MOV     C,L             ; 5
        LXI     D,KT            ; 10
        CALL    FADD            ; 17
        LHLD    KBP             ; 16  KT = 70 P (the scale of the 5-point sum)
        LXI     D,3             ; 10
        DAD     D               ; 10
        LXI     D,K70           ; 10
        LXI     B,KT            ; 10
        CALL    FMUL            ; 17
        POP     B               ; 10  (BC) = K * KT, K = 1/(70 h) host-written, as RATE ends
        LXI     H,KT            ; 10
        LXI     D,RATEK         ; 10
        JMP     FMUL            ; 10
KEND:
        ORG     RATE
        JMP     KRATE           ; 10  RATE's entry becomes the filter
        ORG     KEND
