; $ in an 8-bit operand is the address of its own line.
        ORG     0F0H
        MVI     A,$+0FH
        MVI     A,$+0FH
        END
;==== expected
error: {file}:4: operand '$+0FH' = 257 (0x0101) does not fit in 8 bits (-128..255)
