        ORG     0
        ADI     -129
        END
;==== expected
error: {file}:2: operand '-129' = 65407 (0xff7f) does not fit in 8 bits (-128..255)
