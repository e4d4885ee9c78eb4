; gain_window.asm - the control ROM's gains from the gain computer (docs/controller.md "The gain computer")
;
; Assembled after controller.asm, fp24.asm, heading.asm and trim.asm, before the tables: step 4 of the pass keeps
; its table row (GAINS + 24 n) until the gain computer has posted a set (WVALID), then takes the bank of
; the shared window that SEQ's low bit names. The patch replaces the SHLD GPTR at GSET with a JMP here.

GWIN:   SHLD    GPTR            ; the table row
        LDA     WVALID
        ORA     A
        JZ      GSET+3          ; nothing posted yet: fly on the table
        LDA     WSEQ
        ANI     1
        LXI     H,WBANK0
        JZ      GWIN1
        LXI     H,WBANK1
GWIN1:  SHLD    GPTR
        JMP     GSET+3
GWEND:
        ORG     GSET
        JMP     GWIN            ; 3 bytes over the 3 of SHLD GPTR
        ORG     GWEND
        END
