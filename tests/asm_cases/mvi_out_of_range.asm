        ORG     0
        NOP
        MVI     A,300
        END
;==== expected
error: {file}:3: operand '300' = 300 (0x012c) does not fit in 8 bits (-128..255)
