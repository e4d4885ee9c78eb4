; gain_window.asm - the control ROM's gains from the gain computer (docs/controller.md "The gain computer")
;
; Assembled last, after the constants (controller_tables.asm built without the gain table: GAINS ends the
; constants and no table follows), so every byte before GAINS is the table ROM's but the patch at GSET.
; Step 4 still computes its row GAINS + 24 n (the same code and T-states as the table ROM), but GWIN does
; not use it: until the gain computer has posted a set (WVALID) GPTR points at GZERO, 8 fp24 zeros, so the
; depth/pitch law gives zero plane orders (the planes held at their zero order) until the first set; then
; at the bank of the shared window that SEQ's low bit names. The patch replaces the SHLD GPTR at GSET with a
; JMP here.

GWIN:   LXI     H,GZERO         ; nothing posted yet: no gains (this ROM carries no table)
        LDA     WVALID
        ORA     A
        JZ      GWIN1
        LDA     WSEQ
        ANI     1
        LXI     H,WBANK0
        JZ      GWIN1
        LXI     H,WBANK1
GWIN1:  SHLD    GPTR
        JMP     GSET+3
; G(1,1)..G(4,1), G(1,2)..G(4,2) before the first set: fp24 0 is three zero bytes (fp24.from_float(0.0))
GZERO:  DB      0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0
        DB      0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0
GWEND:
        ORG     GSET
        JMP     GWIN            ; 3 bytes over the 3 of SHLD GPTR
        ORG     GWEND
        END
