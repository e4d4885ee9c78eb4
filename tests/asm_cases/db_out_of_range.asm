        ORG     0
VAL     EQU     1FFH
        DB      1, VAL, 3
        END
;==== expected
error: {file}:3: operand 'VAL' = 511 (0x01ff) does not fit in 8 bits (-128..255)
