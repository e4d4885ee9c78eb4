; controller.asm - Dockhorn (1976) depth-and-pitch autopilot as sampled 8080 firmware (docs/controller.md)
;
; Assembled as [controller_equ.asm (generated from channels.py), controller.asm, fp24.asm, heading.asm,
; trim.asm, (kalman.asm), controller_tables.asm (generated: weights, constants, then the gain table as a
; blob)] by build/roms.py.
;
; Reset: clear RAM, K = 1/(70 h) for h = 0.5 s, then EI / HLT. Each RST 7 (the sampling interrupt) runs one
; control pass and returns to EI / HLT. One pass:
;   1. read the A/D words, push depth and pitch into their 5-sample histories (the first sample fills them);
;   2. errors z - zord, theta - thetaord as 24-bit integers, cut by the limiter when switch bit 0 is set;
;   3. rates: S = sum w_k y_k (24-bit integer, w = 26 -27 -40 -13 54), rate = float(S) * K;
;   4. IU = clamp(floor(speed counts / 1000), 1, 18), iw1, iw2 clamped to 1..5, gain row GAINS + 24 n;
;   5. c clamped to 8..12, r = 1/c by integer long division, correctly rounded;
;   6. per plane: sum G(I,J) Y_I, times r_J, FINTEG (saturating) -> D/A word;
;   7. the heading autopilot and the trim loop (heading.asm, trim.asm) when switched on; flags; status.
; The ROM gains G(I,J) = F(I,J) * LSB_I * 2^10 / DAC_LSB fold every channel scale into the table, so the
; pass works in counts: D/A counts = (1/c counts) * sum G * Y (Y in A/D counts and counts/s).

        ORG     0
        JMP     START
        ORG     0038H           ; RST 7: the sampling interrupt
        JMP     PASS

        ORG     0040H
; ---- RAM (RATEK, the host-written K, is at 8010H: channels.RAM_RATE_SCALE) ---------------------------------
HISTZ   EQU     8020H           ; depth history: 5 signed words (counts), oldest first
HISTT   EQU     802AH           ; pitch history
NSAMP   EQU     8034H           ; 0 until the first sample is in the histories
PASSN   EQU     8035H           ; pass counter (low byte goes to PSTATUS)
FLAGS   EQU     8036H           ; clamp flags of this pass (word)
ACC     EQU     8038H           ; 24-bit integer accumulator, little endian
SWB     EQU     803BH           ; switch byte of this pass
IUV     EQU     803CH           ; IU 1..18
IW1V    EQU     803DH           ; iw1 1..5
IW2V    EQU     803EH           ; iw2 1..5
YV      EQU     8040H           ; Y1..Y4 (fp24): depth error, depth rate, pitch error, pitch rate
RECIP1  EQU     8050H           ; 1/c1 (1/counts)
RECIP2  EQU     8053H           ; 1/c2
TMP1    EQU     8059H
SUM     EQU     8060H
PROD    EQU     8063H
GPTR    EQU     8068H           ; gain pointer
RPTR    EQU     8072H
DACS    EQU     8076H           ; stern D/A word
DACB    EQU     8078H           ; bow D/A word
UV      EQU     807AH           ; RATE: the 5 history samples as unsigned words (y + 8000H)
PACC    EQU     8084H           ; RATE: P (24-bit)
RAMTOP  EQU     8100H           ; end of the cleared area

START:  LXI     SP,0FF00H
        LXI     H,RATEK         ; clear RATEK..RAMTOP-1
        MVI     B,LOW (RAMTOP-RATEK)
        XRA     A
CLR:    MOV     M,A
        INX     H
        DCR     B
        JNZ     CLR
        LXI     H,DEFK          ; K for h = 0.5 s until the host writes its own
        LXI     D,RATEK
        MVI     B,3
CPY:    MOV     A,M
        STAX    D
        INX     H
        INX     D
        DCR     B
        JNZ     CPY
        LXI     H,ZEROW         ; the rudder and pump orders start at 0 (8000H)
        CALL    OUTRUD
        CALL    TRIMOFF
IDLE:   EI
        HLT                     ; wait for the sampling interrupt
        JMP     IDLE

; ---- one control pass --------------------------------------------------------------------------------------
PASS:   LXI     H,0
        SHLD    FLAGS
        IN      PSWITCH
        STA     SWB
        ; 1. samples into the histories
        IN      PDEPTH
        MOV     L,A
        IN      PDEPTH+1
        XRI     80H
        MOV     H,A             ; HL = depth counts (signed)
        LXI     D,HISTZ
        CALL    PUSHH
        IN      PPITCH
        MOV     L,A
        IN      PPITCH+1
        XRI     80H
        MOV     H,A
        LXI     D,HISTT
        CALL    PUSHH
        MVI     A,1
        STA     NSAMP
        ; 2. errors, limited
        LHLD    HISTZ+8
        XCHG                    ; DE = depth
        IN      PZORD
        MOV     L,A
        IN      PZORD+1
        XRI     80H
        MOV     H,A             ; HL = ordered depth
        CALL    SUB24           ; ACC = DE - HL
        LXI     H,ZLIM
        LXI     D,FDEPTHLIMITED
        CALL    LIMIT
        LXI     B,YV
        CALL    FLT24
        LHLD    HISTT+8
        XCHG
        IN      PTORD
        MOV     L,A
        IN      PTORD+1
        XRI     80H
        MOV     H,A
        CALL    SUB24
        LXI     H,TLIM
        LXI     D,FPITCHLIMITED
        CALL    LIMIT
        LXI     B,YV+6
        CALL    FLT24
        ; 3. rates
        LXI     H,HISTZ
        LXI     B,YV+3
        CALL    RATE
        LXI     H,HISTT
        LXI     B,YV+9
        CALL    RATE
        ; 4. table index
        IN      PSPEED
        MOV     L,A
        IN      PSPEED+1
        XRI     80H
        MOV     H,A             ; HL = speed counts (signed)
        MVI     C,0
        ORA     A
        JM      IU2             ; negative speed: IU = 0 before clamping
        ; C = floor(HL / 1000) (0..32) by restoring binary steps; anything above 18 clamps the same
        LXI     D,-(16*UPERIU)
        DAD     D               ; carry: HL >= 16 * 1000
        JC      IUS16
        LXI     D,16*UPERIU
        DAD     D               ; restore
        JMP     IUN8
IUS16:  MVI     C,16
IUN8:   LXI     D,-(8*UPERIU)
        DAD     D               ; carry: HL >= 8 * 1000
        JC      IUS8
        LXI     D,8*UPERIU
        DAD     D               ; restore
        JMP     IUN4
IUS8:  MOV     A,C
        ADI     8
        MOV     C,A
IUN4:   LXI     D,-(4*UPERIU)
        DAD     D               ; carry: HL >= 4 * 1000
        JC      IUS4
        LXI     D,4*UPERIU
        DAD     D               ; restore
        JMP     IUN2
IUS4:  MOV     A,C
        ADI     4
        MOV     C,A
IUN2:   LXI     D,-(2*UPERIU)
        DAD     D               ; carry: HL >= 2 * 1000
        JC      IUS2
        LXI     D,2*UPERIU
        DAD     D               ; restore
        JMP     IUN1
IUS2:  MOV     A,C
        ADI     2
        MOV     C,A
IUN1:   LXI     D,-UPERIU
        DAD     D               ; carry: HL >= 1000
        JNC     IU2
        INR     C
IU2:    MOV     A,C
        ORA     A
        JNZ     IU3
        LXI     H,FSPEEDLOW
        CALL    SETF
        MVI     C,IUMIN
        JMP     IU4
IU3:    CPI     IUMAX+1
        JC      IU4
        LXI     H,FSPEEDHIGH
        CALL    SETF
        MVI     C,IUMAX
IU4:    MOV     A,C
        STA     IUV
        OUT     PIU
        IN      PIW1
        MOV     L,A
        IN      PIW1+1
        MOV     H,A
        LXI     D,FIW1
        CALL    CLAMPW
        STA     IW1V
        IN      PIW2
        MOV     L,A
        IN      PIW2+1
        MOV     H,A
        LXI     D,FIW2
        CALL    CLAMPW
        STA     IW2V
        ; GPTR = GAINS + 24 * ((IU-1)*25 + (IW1-1)*5 + (IW2-1))
        LDA     IUV
        DCR     A
        MOV     L,A
        MVI     H,0
        MOV     D,H
        MOV     E,L
        DAD     H
        DAD     H
        DAD     H               ; 8n
        MOV     B,H
        MOV     C,L
        DAD     H               ; 16n
        DAD     B               ; 24n
        DAD     D               ; 25n
        LDA     IW1V
        DCR     A
        MOV     E,A
        ADD     A
        ADD     A
        ADD     E               ; 5 (iw1-1)
        MOV     E,A
        MVI     D,0
        DAD     D
        LDA     IW2V
        DCR     A
        MOV     E,A
        DAD     D               ; n
        MOV     D,H
        MOV     E,L
        DAD     H
        DAD     D               ; 3n
        DAD     H
        DAD     H
        DAD     H               ; 24n
        LXI     D,GAINS
        DAD     D
GSET:   SHLD    GPTR            ; gain_window.asm patches this for gains from the gain computer
        ; 5. reciprocals of the control weights
        IN      PC1
        MOV     L,A
        IN      PC1+1
        MOV     H,A
        LXI     D,FC1
        LXI     B,RECIP1
        CALL    RECIPC
        IN      PC2
        MOV     L,A
        IN      PC2+1
        MOV     H,A
        LXI     D,FC2
        LXI     B,RECIP2
        CALL    RECIPC
        ; 6. the two plane orders
        LXI     H,RECIP1
        SHLD    RPTR
        CALL    PLANE
        SHLD    DACS
        MOV     A,L
        OUT     PSTERN
        MOV     A,H
        OUT     PSTERN+1
        LXI     D,FSTERNSATURATED
        CALL    SATCHK
        LXI     H,RECIP2
        SHLD    RPTR
        CALL    PLANE
        SHLD    DACB
        MOV     A,L
        OUT     PBOW
        MOV     A,H
        OUT     PBOW+1
        LXI     D,FBOWSATURATED
        CALL    SATCHK
        LDA     SWB             ; heading autopilot, trim loop (heading.asm): when on, or on in the last pass
        ANI     SWHDG+SWTRIM
        MOV     B,A
        LDA     AUXPREV
        ORA     B
        CNZ     AUXLAW
        LHLD    FLAGS
        MOV     A,L
        OUT     PFLAGS
        MOV     A,H
        OUT     PFLAGS+1
        LXI     H,PASSN
        INR     M
        MOV     A,M
        OUT     PSTATUS         ; last: the pass is done
        RET                     ; back to EI / HLT

; ---- PUSHH: push the sample HL into the 5-word history at DE (the first sample fills all five) -------------
PUSHH:  LDA     NSAMP
        ORA     A
        JZ      PFILL
PUSHN:  PUSH    H               ; PUSHN: push without the first-sample test (heading.asm)
        MOV     H,D
        MOV     L,E
        INX     H
        INX     H               ; HL = base + 2 -> DE = base
        MOV     A,M             ; (unrolled: 8 bytes down by one word)
        STAX    D
        INX     H
        INX     D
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
        INX     H
        INX     D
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
        INX     H
        INX     D
        MOV     A,M
        STAX    D
        INX     H
        INX     D
        POP     H
        XCHG                    ; HL = base + 8, DE = sample
        MOV     M,E
        INX     H
        MOV     M,D
        RET
PFILL:  XCHG
        MVI     B,NHIST
PF1:    MOV     M,E
        INX     H
        MOV     M,D
        INX     H
        DCR     B
        JNZ     PF1
        RET

; ---- SUB24: ACC <- DE - HL, both signed 16-bit, as a 24-bit integer ------------------------------------------
SUB24:  MOV     A,E
        SUB     L
        STA     ACC
        MOV     A,D
        SBB     H
        STA     ACC+1
        SBB     A               ; -borrow
        MOV     C,A
        MOV     A,D
        RAL
        SBB     A               ; sign extension of DE
        ADD     C
        MOV     C,A
        MOV     A,H
        RAL
        SBB     A               ; sign extension of HL (0 or FF)
        CMA
        INR     A               ; minus it (0 or 1)
        ADD     C
        STA     ACC+2
        RET

; ---- LIMIT: if the limiter switch is on, clamp ACC to +-HL (0 < HL < 8000H) and set flag DE if it cut -------
LIMIT:  LDA     SWB
        ANI     SWLIM
        RZ
LIMITA: PUSH    D               ; LIMITA: the same clamp whatever the switch (heading.asm)
        LDA     ACC             ; A:B:C = ACC - HL
        SUB     L
        MOV     C,A
        LDA     ACC+1
        SBB     H
        MOV     B,A
        LDA     ACC+2
        SBI     0
        JM      LIM2            ; ACC < HL
        ORA     B
        ORA     C
        JZ      LIMOK           ; ACC = HL: not cut
        SHLD    ACC             ; ACC > HL: ACC = HL
        XRA     A
        STA     ACC+2
        JMP     LIMFL
LIM2:   LDA     ACC             ; sign of ACC + HL
        ADD     L
        LDA     ACC+1
        ADC     H
        LDA     ACC+2
        ACI     0
        JP      LIMOK           ; ACC >= -HL: not cut
        MOV     A,L             ; ACC = -HL
        CMA
        MOV     L,A
        MOV     A,H
        CMA
        MOV     H,A
        INX     H
        SHLD    ACC
        MVI     A,0FFH
        STA     ACC+2
LIMFL:  POP     H
        JMP     SETF
LIMOK:  POP     D
        RET

; ---- SETF: FLAGS <- FLAGS or HL (A, DE, HL clobbered; BC kept) ---------------------------------------------
SETF:   XCHG
        LHLD    FLAGS
        MOV     A,L
        ORA     E
        MOV     L,A
        MOV     A,H
        ORA     D
        MOV     H,A
        SHLD    FLAGS
        RET

; ---- FLT24: (BC) <- the 24-bit signed integer ACC as fp24, rounded to nearest (ties away from zero) --------
FLT24:  LHLD    ACC             ; L low, H middle
        LDA     ACC+2
        MOV     D,A             ; D bit 7: sign
        ORA     A
        JP      FL1
        MOV     A,L             ; magnitude: negate A:H:L
        CMA
        MOV     L,A
        MOV     A,H
        CMA
        MOV     H,A
        LDA     ACC+2
        CMA
        INX     H
        MOV     E,A
        MOV     A,H
        ORA     L
        MOV     A,E
        JNZ     FL1
        INR     A               ; carry out of the low word
FL1:    MVI     E,64+24
        ORA     A
        JNZ     FL3
        MOV     A,H             ; shift a byte
        MOV     H,L
        MVI     L,0
        MVI     E,64+16
        ORA     A
        JNZ     FL3
        MOV     A,H             ; and another
        MVI     H,0
        MVI     E,64+8
        ORA     A
        JZ      FLZ
FL3:    ORA     A
        JM      FL5
FL4:    DAD     H               ; A:H:L <<= 1
        RAL
        DCR     E
        ORA     A
        JP      FL4
FL5:    PUSH    B
        MOV     B,A             ; B:H mantissa, L guard
        MOV     A,L
        ADD     A               ; carry = guard bit 7: round up
        JNC     FL6
        INR     H
        JNZ     FL6
        INR     B
        JNZ     FL6
        MVI     B,80H           ; FFFF + 1: mantissa 8000H, exponent + 1
        INR     E
FL6:    MOV     A,D
        ANI     80H
        ORA     E
        MOV     E,A
        MOV     A,B
        POP     B
        STAX    B
        INX     B
        MOV     A,H
        STAX    B
        INX     B
        MOV     A,E
        STAX    B
        RET
FLZ:    XRA     A
        STAX    B
        INX     B
        STAX    B
        INX     B
        STAX    B
        RET

; ---- IMAC: ACC <- ACC + DE * A (DE signed 16-bit, A signed 8-bit, -127..127) --------------------------------
; A general multiply-accumulate for other weight sets; the pass's RATE uses its hard-coded weights instead.
IMAC:   MOV     B,A
        MOV     A,D
        RAL
        SBB     A
        MOV     C,A             ; C:D:E = DE sign-extended
        MOV     A,B
        ORA     A
        JP      IM1
        CMA
        INR     A
        MOV     B,A             ; B = |w|, C:D:E negated
        MOV     A,E
        CMA
        MOV     E,A
        MOV     A,D
        CMA
        MOV     D,A
        MOV     A,C
        CMA
        MOV     C,A
        INX     D
        MOV     A,D
        ORA     E
        JNZ     IM1
        INR     C
IM1:    MOV     A,B
        ORA     A               ; carry clear for RAR
        RZ
IM2:    RAR                     ; next multiplier bit -> carry
        MOV     B,A
        JNC     IM3
        LXI     H,ACC
        MOV     A,M
        ADD     E
        MOV     M,A
        INX     H
        MOV     A,M
        ADC     D
        MOV     M,A
        INX     H
        MOV     A,M
        ADC     C
        MOV     M,A
IM3:    XCHG
        DAD     H               ; C:D:E <<= 1
        XCHG
        MOV     A,C
        RAL
        MOV     C,A
        MOV     A,B
        ORA     A
        JNZ     IM2
        RET

; ---- RATE: (BC) <- K * S, S = 26 u0 - 27 u1 - 40 u2 - 13 u3 + 54 u4 over the history at HL (counts/s) ------
; u_k = y_k + 8000H (unsigned: the weights sum to 0, so S is the same as on the signed counts y_k). The
; weights are hard-coded (firmware_build checks channels.DERIVATIVE_WEIGHTS against them): S = P - N with
; P = 26 u0 + 54 u4 and N = 27 u1 + 40 u2 + 13 u3, each by Horner's rule over the weights' bits in the
; 24-bit register accumulator C:HL (P, N < 80 * 2^16 < 2^23, so S fits 24-bit two's complement exactly).
RATE:   PUSH    B
        LXI     D,UV            ; u_k = y_k xor 8000H into UV
RATEU:  MVI     B,NHIST         ; RATEU: entry past the Kalman ROM's JMP KRATE (heading.asm's HRATE)
RTC:    MOV     A,M
        STAX    D
        INX     H
        INX     D
        MOV     A,M
        XRI     80H
        STAX    D
        INX     H
        INX     D
        DCR     B
        JNZ     RTC
        MVI     C,0             ; P: bits 5..0 of 54 | 26 = u4 | u0+u4 | u0 | u4 | u0+u4 | -
        LHLD    UV+8
        DAD     H               ; C:HL <<= 1
        MOV     A,C
        RAL
        MOV     C,A
        XCHG
        LHLD    UV+0
        DAD     D
        JNC     $+4
        INR     C
        XCHG
        LHLD    UV+8
        DAD     D
        JNC     $+4
        INR     C
        DAD     H               ; C:HL <<= 1
        MOV     A,C
        RAL
        MOV     C,A
        XCHG
        LHLD    UV+0
        DAD     D
        JNC     $+4
        INR     C
        DAD     H               ; C:HL <<= 1
        MOV     A,C
        RAL
        MOV     C,A
        XCHG
        LHLD    UV+8
        DAD     D
        JNC     $+4
        INR     C
        DAD     H               ; C:HL <<= 1
        MOV     A,C
        RAL
        MOV     C,A
        XCHG
        LHLD    UV+0
        DAD     D
        JNC     $+4
        INR     C
        XCHG
        LHLD    UV+8
        DAD     D
        JNC     $+4
        INR     C
        DAD     H               ; C:HL <<= 1
        MOV     A,C
        RAL
        MOV     C,A
        SHLD    PACC
        MOV     A,C
        STA     PACC+2
        MVI     C,0             ; N: bits 5..0 of 40 | 27 | 13 = u2 | u1 | u1+u2+u3 | u3 | u1 | u1+u3
        LHLD    UV+4
        DAD     H               ; C:HL <<= 1
        MOV     A,C
        RAL
        MOV     C,A
        XCHG
        LHLD    UV+2
        DAD     D
        JNC     $+4
        INR     C
        DAD     H               ; C:HL <<= 1
        MOV     A,C
        RAL
        MOV     C,A
        XCHG
        LHLD    UV+2
        DAD     D
        JNC     $+4
        INR     C
        XCHG
        LHLD    UV+4
        DAD     D
        JNC     $+4
        INR     C
        XCHG
        LHLD    UV+6
        DAD     D
        JNC     $+4
        INR     C
        DAD     H               ; C:HL <<= 1
        MOV     A,C
        RAL
        MOV     C,A
        XCHG
        LHLD    UV+6
        DAD     D
        JNC     $+4
        INR     C
        DAD     H               ; C:HL <<= 1
        MOV     A,C
        RAL
        MOV     C,A
        XCHG
        LHLD    UV+2
        DAD     D
        JNC     $+4
        INR     C
        DAD     H               ; C:HL <<= 1
        MOV     A,C
        RAL
        MOV     C,A
        XCHG
        LHLD    UV+2
        DAD     D
        JNC     $+4
        INR     C
        XCHG
        LHLD    UV+6
        DAD     D
        JNC     $+4
        INR     C
        LDA     PACC            ; ACC = P - N
        SUB     L
        STA     ACC
        LDA     PACC+1
        SBB     H
        STA     ACC+1
        LDA     PACC+2
        SBB     C
        STA     ACC+2
        POP     B
        PUSH    B
        CALL    FLT24
        POP     B
        MOV     H,B
        MOV     L,C
        LXI     D,RATEK
        JMP     FMUL

; ---- CLAMPW: A <- clamp(HL - 8000H, IWMIN, IWMAX), flag DE if clamped ---------------------------------------
CLAMPW: MOV     A,H
        XRI     80H
        JM      CWLO
        ORA     A
        JNZ     CWHI
        MOV     A,L
        ORA     A
        JZ      CWLO
        CPI     IWMAX+1
        RC
CWHI:   XCHG
        CALL    SETF
        MVI     A,IWMAX
        RET
CWLO:   XCHG
        CALL    SETF
        MVI     A,IWMIN
        RET

; ---- RECIPC: (BC) <- 1 / clamp(c, CMIN, CMAX) for the c word HL, correctly rounded; flag DE if clamped -------
; For C = c counts in 8193..12288, q = floor(2^30 / C) has 17 bits (bit 16 always set): restoring division,
; 16 steps after the first. M = (q + 1) >> 1 = round(2^29 / C) is the mantissa of 1/C = M * 2^-29.
; C = 8192 gives exactly 2^-13.
RECIPC: PUSH    B
        MOV     A,H
        XRI     80H
        MOV     H,A             ; HL = signed counts
        JM      RCLO
        PUSH    D
        LXI     D,-CMIN
        DAD     D               ; carry: c >= CMIN
        POP     D
        JNC     RCLO
        PUSH    H
        PUSH    D
        LXI     D,-(CMAX-CMIN+1)
        DAD     D               ; carry: c > CMAX
        POP     D
        POP     H
        JNC     RCOK
        LXI     H,CMAX-CMIN
        JMP     RCFL
RCLO:   LXI     H,0
RCFL:   PUSH    H
        XCHG
        CALL    SETF
        POP     H
RCOK:   MOV     A,H             ; HL = c - CMIN, 0..CMAX-CMIN
        ORA     L
        JZ      RCMIN
        LXI     D,CMIN
        DAD     D               ; HL = C
        MOV     B,H
        MOV     C,L             ; BC = C
        MOV     A,L
        CMA
        MOV     E,A
        MOV     A,H
        CMA
        MOV     D,A
        INX     D               ; DE = -C
        LXI     H,4000H
        DAD     D               ; R = 2^14 - C: quotient bit 16 is 1
        MVI     A,1             ; quotient bits 15..8 shift into A; the sentinel 1 ends the loop
RD1:    DAD     H               ; R = 2R (< 2C < 8000H)
        DAD     D               ; carry: 2R >= C (the bit), HL = 2R - C
        JC      RD2
        DAD     B               ; 2R < C: back to 2R (that carry is not the bit: clear it)
        ORA     A
RD2:    RAL
        JNC     RD1             ; until the sentinel falls out
        PUSH    PSW
        MVI     A,1             ; bits 7..0
RD3:    DAD     H
        DAD     D
        JC      RD4
        DAD     B
        ORA     A
RD4:    RAL
        JNC     RD3
        MOV     C,A
        POP     PSW
        MOV     B,A             ; BC = quotient bits 15..0
        INX     B               ; (q + 1) >> 1 with q = 1:BC; BC < FFFFH for C > 8192
        MOV     A,B
        ORA     A
        RAR
        MOV     B,A
        MOV     A,C
        RAR
        MOV     C,A
        MOV     A,B
        ORI     80H             ; + 8000H: the mantissa
        POP     H
        MOV     M,A
        INX     H
        MOV     M,C
        INX     H
        MVI     M,64-13         ; 1/C = M * 2^-16 * 2^-13
        RET
RCMIN:  POP     H               ; 1/8192 = 8000H * 2^-16 * 2^-12
        MVI     M,80H
        INX     H
        MVI     M,0
        INX     H
        MVI     M,64-12
        RET

; ---- PLANE: HL <- D/A word of r * sum_I G(I,J) Y_I; GPTR at G(1,J) on entry, at G(1,J+1) on return ----------
PLANE:  LHLD    GPTR
        XCHG
        LXI     H,YV
        LXI     B,SUM
        CALL    FMUL            ; SUM = Y1 G1
        LXI     H,YV+3
        CALL    PTERM           ; SUM += Y2 G2
        LXI     H,YV+6
        CALL    PTERM
        LXI     H,YV+9
        CALL    PTERM
        LHLD    GPTR
        LXI     D,3
        DAD     D
        SHLD    GPTR
        LHLD    RPTR
        XCHG
        LXI     H,SUM
        LXI     B,SUM
        CALL    FMUL
        LXI     H,SUM
        JMP     FINTEG

; ---- PTERM: GPTR += 3; SUM <- SUM + (HL) * (GPTR) -------------------------------------------------------------
PTERM:  PUSH    H
        LHLD    GPTR
        LXI     D,3
        DAD     D
        SHLD    GPTR
        XCHG
        POP     H
        LXI     B,PROD
        CALL    FMUL
        LXI     H,SUM
        LXI     D,PROD
        LXI     B,SUM
        JMP     FADD

; ---- SATCHK: flag DE if the D/A word HL is at 0000H or FFFFH ------------------------------------------------
SATCHK: MOV     A,H
        ORA     L
        JZ      SAT1
        MOV     A,H
        ANA     L
        INR     A
        RNZ
SAT1:   XCHG
        JMP     SETF

; ---- the fp24 library (fp24.asm) follows at the page offset it had before heading.asm and trim.asm ----------
; FADD enters its unrolled shifts at ANU + 2 d and spends 5 T-states more when that address crosses a page, so
; a library moved within its page would change the depth pass's T-states (not its results) by multiples of 5.
FPPAGE  EQU     5AH             ; low byte of FSUB in every ROM since the Kalman ROMs (docs/controller.md)
        ORG     ((($ - FPPAGE + 0FFH) / 100H) * 100H) + FPPAGE
