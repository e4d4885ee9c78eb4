; fp24.asm - 3-byte floating point for the Intel 8080 (Dockhorn 1976 format, see controller_fmu/README.md)
;
; Format: [mantissa high, mantissa low, exponent]; mantissa normalized (bit 15 set), exponent byte bit 7 =
; sign, bits 0-6 = exponent + 64. Zero = 00 00 00 (any value whose mantissa high byte is 0 reads as zero).
; Rounding: to nearest, ties away from zero. Overflow saturates to +-FFFF*2^47, underflow flushes to zero.
; The Python model controller_fmu/fp24.py follows these steps bit for bit.
;
; Calling convention (all routines; registers not named as results are clobbered, flags too):
;   FADD, FSUB, FMUL   (BC) <- (HL) op (DE)   operands and result 3 bytes in memory, result may alias
;   FNEG               (BC) <- -(HL)
;   FSCALE             (BC) <- (HL) * 2^A     A = signed power of two, -128..127
;   FFLOAT             (BC) <- HL             HL = 16-bit offset binary word (8000H = 0)
;   FINTEG             HL <- (HL)             offset binary, rounded, saturated to 0000H..FFFFH
;   FCMP               A <- 1, 0, 0FFH as (HL) >, =, < (DE); flags from ORA A (Z equal, M less)
;   FSGN               A <- 1, 0, 0FFH as (HL) >0, =0, <0; flags from ORA A; HL preserved
; The routines use the scratch bytes FPRAM..FPRAM+5 and are not re-entrant (do not call them from an
; interrupt handler while the main program is inside one).
;
; This file has no ORG: it is assembled after the program that includes it (toolchain.assemble takes a list).

FPRAM   EQU     8000H           ; 6 scratch bytes, the first bytes of RAM (docs/8080.md memory map)
XRAW    EQU     FPRAM           ; exponent byte of x (after ordering: the larger magnitude)
YRAW    EQU     FPRAM+1         ; exponent byte of y
RSIGN   EQU     FPRAM+2         ; sign of the result, 00H or 80H
REXP    EQU     FPRAM+3         ; multiply: exponent before normalisation
STICKY  EQU     FPRAM+4         ; add: 0FFH when alignment shifted out non-zero bits
YFLIP   EQU     FPRAM+5         ; 80H for FSUB, 00H for FADD

; ---------------------------------------------------------------------------------------------------------
; FSUB / FADD
FSUB:   MVI     A,80H
        JMP     FADD0
FADD:   XRA     A
FADD0:  STA     YFLIP
        PUSH    B               ; result pointer, popped by FPACK / FSTZ / the early exits
        MOV     B,M             ; x -> BC, exponent byte -> XRAW
        INX     H
        MOV     C,M
        INX     H
        MOV     A,M
        STA     XRAW
        XCHG                    ; HL -> y
        MOV     D,M
        INX     H
        MOV     E,M
        INX     H
        LDA     YFLIP
        XRA     M
        STA     YRAW
        MOV     H,B             ; HL = Mx, DE = My
        MOV     L,C
        MOV     A,H
        ORA     A
        JZ      ARETY           ; x = 0: result y
        MOV     A,D
        ORA     A
        JZ      ARETX           ; y = 0: result x
        LDA     XRAW
        ANI     7FH
        MOV     B,A             ; B = ex
        LDA     YRAW
        ANI     7FH
        MOV     C,A             ; C = ey
        MOV     A,B             ; order: (ex, Mx) >= (ey, My)
        CMP     C
        JC      ASWAP
        JNZ     AORD
        MOV     A,H
        CMP     D
        JC      ASWAP
        JNZ     AORD
        MOV     A,L
        CMP     E
        JNC     AORD
ASWAP:  XCHG
        MOV     A,B
        MOV     B,C
        MOV     C,A
        LDA     XRAW
        PUSH    PSW
        LDA     YRAW
        STA     XRAW
        POP     PSW
        STA     YRAW
AORD:   LDA     XRAW            ; result sign = sign of the larger operand
        ANI     80H
        STA     RSIGN
        MOV     A,B
        SUB     C               ; A = d = ex - ey >= 0
        CPI     18
        JNC     ARETX           ; y cannot change the rounded result
        XCHG                    ; DE = Mx, HL = My
        MOV     C,A             ; C = d
        XRA     A
        STA     STICKY
        MOV     A,C
        CPI     9
        JNC     AFAR
        ; d = 0..8: A:H:L = My << (8 - d), nothing falls off: enter the unrolled shifts at ANU + 2 d
        PUSH    H               ; My
        LXI     H,ANU
        ADD     A               ; A = 2 d
        ADD     L
        MOV     L,A
        JNC     ANEAR0
        INR     H
ANEAR0: XTHL                    ; HL = My, the entry on the stack
        XRA     A
        RET
ANU:    DAD     H               ; 8 x (A:H:L <<= 1)
        RAL
        DAD     H
        RAL
        DAD     H
        RAL
        DAD     H
        RAL
        DAD     H
        RAL
        DAD     H
        RAL
        DAD     H
        RAL
        DAD     H
        RAL
        JMP     AALGN
AFAR:   CPI     17
        JZ      AD17
        ; d = 9..16: 0:My << (16 - d); aligned y = 0:A:H, the bits in L fell off
        MVI     A,16
        SUB     C
        MOV     C,A
        XRA     A
        INR     C
AFAR1:  DCR     C
        JZ      AFAR2
        DAD     H
        RAL
        JMP     AFAR1
AFAR2:  MOV     C,A             ; sticky <- L <> 0
        MOV     A,L
        ORA     A
        JZ      AFAR3
        MVI     A,0FFH
        STA     STICKY
AFAR3:  MOV     L,H
        MOV     H,C
        XRA     A               ; A:H:L = 0 : high : mid
        JMP     AALGN
AD17:   MOV     A,L             ; d = 17: aligned y = 0:0:(mh >> 1), the rest fell off
        MOV     L,H
        ORA     A               ; non-zero low byte is sticky
        JZ      AD17A
        MVI     A,0FFH
        STA     STICKY
AD17A:  MOV     A,L
        RAR                     ; carry from ORA A is clear
        MOV     L,A
        JNC     AD17B
        MVI     A,0FFH
        STA     STICKY
AD17B:  MVI     H,0
        XRA     A
AALGN:  ; aligned y = A:H:L (high, mid, guard); x = D:E:00; B = exponent
        MOV     C,A             ; C = y high
        PUSH    H
        LXI     H,YRAW
        LDA     XRAW
        XRA     M
        POP     H
        JM      ASUBT
        ; equal signs: H:L:C = D:E:00 + C:H:L
        MOV     A,E
        ADD     H
        MOV     H,A
        MOV     A,D
        ADC     C
        MOV     C,L             ; MOVs keep the carry of ADC
        MOV     L,H
        MOV     H,A
        JNC     FRND
        MOV     A,H             ; carry out: shift right with the carry in, exponent + 1
        RAR
        MOV     H,A
        MOV     A,L
        RAR
        MOV     L,A
        MOV     A,C
        RAR
        MOV     C,A
        INR     B
        JMP     FRND
ASUBT:  ; different signs: H:L:C = D:E:00 - C:H:L - sticky (the floor of the exact difference)
        LDA     STICKY
        ADD     A               ; carry = sticky
        MVI     A,0
        SBB     L
        MOV     L,A
        MOV     A,E
        SBB     H
        MOV     H,A
        MOV     A,D
        SBB     C
        MOV     C,L
        MOV     L,H
        MOV     H,A
        ORA     L
        ORA     C
        JZ      FSTZ            ; exact cancellation
ANB:    MOV     A,H             ; normalise a byte at a time while the high byte is empty
        ORA     A
        JNZ     ANBIT
        MOV     H,L
        MOV     L,C
        MVI     C,0
        MOV     A,B
        SUI     8
        MOV     B,A
        JMP     ANB
ANBIT:  JM      FRND
ANB1:   DAD     H               ; then a bit at a time
        MOV     A,C
        ADD     A
        MOV     C,A
        JNC     ANB2
        INX     H
ANB2:   DCR     B
        MOV     A,H
        ORA     A
        JP      ANB1
        JMP     FRND
ARETY:  MOV     A,D             ; x = 0: result y (or zero)
        ORA     A
        JZ      FSTZ
        POP     H
        MOV     M,D
        INX     H
        MOV     M,E
        INX     H
        LDA     YRAW
        MOV     M,A
        RET
ARETX:  XCHG                    ; result the larger operand unchanged: mantissa in HL, exponent XRAW
        POP     H
        MOV     M,D
        INX     H
        MOV     M,E
        INX     H
        LDA     XRAW
        MOV     M,A
        RET

; ---------------------------------------------------------------------------------------------------------
; FRND: round H:L:C (mantissa, guard) half away from zero and store it with exponent B and sign RSIGN at
; the pointer on the stack. B = 00H..7FH in range, 80H..BFH overflow (saturate), C0H..FFH underflow (zero).
FRND:   MOV     A,C
        ADD     A
        JNC     FPACK
        INX     H
        MOV     A,H
        ORA     L
        JNZ     FPACK
        MVI     H,80H           ; FFFF + 1: mantissa 8000H, exponent + 1
        INR     B
FPACK:  MOV     A,B
        ORA     A
        JP      FPK2
        CPI     0C0H
        JNC     FSTZ
        LXI     H,0FFFFH        ; overflow: largest magnitude
        MVI     B,7FH
FPK2:   XCHG
        POP     H
        MOV     M,D
        INX     H
        MOV     M,E
        INX     H
        LDA     RSIGN
        ORA     B
        MOV     M,A
        RET
FSTZ:   POP     H               ; store zero at the pointer on the stack
        XRA     A
        MOV     M,A
        INX     H
        MOV     M,A
        INX     H
        MOV     M,A
        RET

; ---------------------------------------------------------------------------------------------------------
; FMUL: 16 x 16 -> 32-bit product from two 16 x 8 partial products, normalise by at most one bit, round.
FMUL:   PUSH    B
        XCHG                    ; HL -> y
        MOV     B,M
        INX     H
        MOV     C,M
        INX     H
        MOV     A,M
        STA     YRAW            ; BC = My
        XCHG                    ; HL -> x
        MOV     D,M
        INX     H
        MOV     E,M
        INX     H
        MOV     A,M
        STA     XRAW            ; DE = Mx
        MOV     A,B
        ORA     A
        JZ      FSTZ
        MOV     A,D
        ORA     A
        JZ      FSTZ
        LDA     YRAW
        MOV     H,A
        LDA     XRAW
        XRA     H
        ANI     80H
        STA     RSIGN
        MOV     A,H
        ANI     7FH
        MOV     H,A
        LDA     XRAW
        ANI     7FH
        ADD     H               ; ex + ey, 0..254
        CPI     63
        JC      FSTZ            ; exponent below -1 even after rounding: underflow
        SUI     64
        STA     REXP            ; -1..190
        MOV     A,C
        CALL    MUL8            ; A:H:L = Mx * yl
        MOV     L,H
        MOV     H,A
        PUSH    H               ; (Mx * yl) >> 8
        MOV     A,B
        CALL    MUL8            ; A:H:L = Mx * yh
        POP     D
        MOV     B,A
        MOV     A,L             ; H:L:C = bytes 3, 2, 1 of the product
        ADD     E
        MOV     C,A
        MOV     A,H
        ADC     D
        MOV     L,A
        MOV     A,B
        ACI     0
        MOV     H,A
        LDA     REXP
        MOV     B,A
        MOV     A,H
        ORA     A
        JM      FRND
        DAD     H               ; product < 2^31: one bit left, exponent - 1
        MOV     A,C
        ADD     A
        MOV     C,A
        JNC     FMUL1
        INX     H
FMUL1:  DCR     B
        JMP     FRND

; MUL8: A:H:L = A * DE (8 x 16 bits), DE kept. A holds the unused multiplier bits above the product's top
; bits; the product never reaches them, so ACI 0 cannot disturb them.
MUL8:   LXI     H,0
        DAD     H               ; clears the carry
        RAL
        JNC     MUL81
        DAD     D
        ACI     0
MUL81:  DAD     H
        RAL
        JNC     MUL82
        DAD     D
        ACI     0
MUL82:  DAD     H
        RAL
        JNC     MUL83
        DAD     D
        ACI     0
MUL83:  DAD     H
        RAL
        JNC     MUL84
        DAD     D
        ACI     0
MUL84:  DAD     H
        RAL
        JNC     MUL85
        DAD     D
        ACI     0
MUL85:  DAD     H
        RAL
        JNC     MUL86
        DAD     D
        ACI     0
MUL86:  DAD     H
        RAL
        JNC     MUL87
        DAD     D
        ACI     0
MUL87:  DAD     H
        RAL
        RNC
        DAD     D
        ACI     0
        RET

; ---------------------------------------------------------------------------------------------------------
FNEG:   MOV     A,M
        ORA     A
        JZ      FSCZ
        STAX    B
        INX     H
        INX     B
        MOV     A,M
        STAX    B
        INX     H
        INX     B
        MOV     A,M
        XRI     80H
        STAX    B
        RET

FSCALE: MOV     D,A             ; D = n
        MOV     A,M
        ORA     A
        JZ      FSCZ
        STAX    B               ; copy the mantissa
        INX     H
        INX     B
        MOV     A,M
        STAX    B
        INX     H
        INX     B
        MOV     A,M
        ANI     80H
        MOV     E,A             ; E = sign
        MOV     A,M
        ANI     7FH
        MOV     H,A
        MOV     A,D
        ORA     A
        MOV     A,H
        JM      FSCN
        ADD     D               ; n >= 0: 0..254, overflow when bit 7 is set
        JM      FSCO
FSCST:  ORA     E
        STAX    B
        RET
FSCN:   ADD     D               ; n < 0: carry means e + n >= 0
        JC      FSCST
        DCX     B
        DCX     B
FSCZ:   XRA     A               ; store zero at (BC)
        STAX    B
        INX     B
        STAX    B
        INX     B
        STAX    B
        RET
FSCO:   DCX     B               ; saturate
        DCX     B
        MVI     A,0FFH
        STAX    B
        INX     B
        STAX    B
        INX     B
        MVI     A,7FH
        ORA     E
        STAX    B
        RET

; ---------------------------------------------------------------------------------------------------------
; FFLOAT: offset binary HL -> (BC), exact.
FFLOAT: MOV     A,H
        XRI     80H
        MOV     H,A             ; HL = two's complement value
        ORA     L
        JZ      FSCZ
        MVI     D,0
        MOV     A,H
        ORA     A
        JP      FFL1
        MOV     A,L             ; negative: magnitude = -HL (8000H stays 8000H = 32768)
        CMA
        MOV     L,A
        MOV     A,H
        CMA
        MOV     H,A
        INX     H
        MVI     D,80H
FFL1:   MVI     E,64+16
        MOV     A,H
        ORA     A
        JNZ     FFL2
        MOV     H,L
        MVI     L,0
        MVI     E,64+8
FFL2:   MOV     A,H
        ORA     A
        JM      FFL3
        DAD     H
        DCR     E
        JMP     FFL2
FFL3:   MOV     A,H
        STAX    B
        INX     B
        MOV     A,L
        STAX    B
        INX     B
        MOV     A,E
        ORA     D
        STAX    B
        RET

; FINTEG: (HL) -> HL offset binary, rounded half away from zero, saturated.
FINTEG: MOV     A,M
        ORA     A
        JZ      FIZ
        MOV     D,A
        INX     H
        MOV     E,M
        INX     H
        MOV     A,M
        MOV     B,A             ; B = exponent byte (sign)
        ANI     7FH
        CPI     64
        JC      FIZ             ; |x| < 1/2
        CPI     80
        JNC     FISAT           ; |x| >= 2^15
        MOV     C,A
        MVI     A,79
        SUB     C               ; shifts before the rounding bit: 0..15
        MOV     C,A
        CPI     8
        JC      FI1
        MOV     E,D
        MVI     D,0
        SUI     8
        MOV     C,A
FI1:    INR     C
FI2:    DCR     C
        JZ      FI3
        ORA     A
        MOV     A,D
        RAR
        MOV     D,A
        MOV     A,E
        RAR
        MOV     E,A
        JMP     FI2
FI3:    MOV     A,E             ; DE = (DE + 1) >> 1 with the 17th bit
        ADI     1
        MOV     E,A
        MOV     A,D
        ACI     0
        RAR
        MOV     D,A
        MOV     A,E
        RAR
        MOV     E,A
        MOV     A,B
        ORA     A
        JM      FINEG
        LXI     H,8000H
        DAD     D
        RNC
        LXI     H,0FFFFH        ; +32768 saturates
        RET
FINEG:  MVI     A,0             ; 8000H - magnitude, never below 0
        SUB     E
        MOV     L,A
        MVI     A,80H
        SBB     D
        MOV     H,A
        RET
FIZ:    LXI     H,8000H
        RET
FISAT:  MOV     A,B
        ORA     A
        LXI     H,0FFFFH
        RP
        LXI     H,0
        RET

; ---------------------------------------------------------------------------------------------------------
FSGN:   MOV     A,M
        ORA     A
        RZ
        INX     H
        INX     H
        MOV     A,M
        DCX     H
        DCX     H
        ORA     A
        MVI     A,1
        JP      FSGN1
        MVI     A,0FFH
FSGN1:  ORA     A
        RET

FCMP:   CALL    FSGN            ; B = sign(x) + 1, C = sign(y) + 1 (0, 1, 2 order like the values)
        INR     A
        MOV     B,A
        XCHG
        CALL    FSGN            ; HL -> y, DE -> x
        INR     A
        MOV     C,A
        MOV     A,B
        CMP     C
        JZ      FCMP1
        MVI     A,1
        JNC     FCMPR
        MVI     A,0FFH
FCMPR:  ORA     A
        RET
FCMP1:  DCR     A               ; same sign
        RZ                      ; both zero (A = 0, Z set)
        INX     D               ; compare magnitudes: exponent, mantissa high, mantissa low
        INX     D
        INX     H
        INX     H
        MOV     A,M
        ANI     7FH
        MOV     C,A
        LDAX    D
        ANI     7FH
        CMP     C
        JNZ     FCMPD
        DCX     D
        DCX     D
        DCX     H
        DCX     H
        LDAX    D
        CMP     M
        JNZ     FCMPD
        INX     D
        INX     H
        LDAX    D
        CMP     M
        JNZ     FCMPD
        XRA     A
        RET
FCMPD:  MVI     A,1             ; carry: |x| < |y|
        JNC     FCMPE
        MVI     A,0FFH
FCMPE:  DCR     B               ; B = 0 for negative operands: flip
        JP      FCMPR
        CMA
        INR     A
        ORA     A
        RET
