        ORG     0
PORT    EQU     100H
        OUT     PORT
        END
;==== expected
error: {file}:3: operand 'PORT' = 256 (0x0100) does not fit in 8 bits (-128..255)
