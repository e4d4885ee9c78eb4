        ORG     0
        RST     8
        END
;==== expected
error: {file}:2: RST operand must be 0-7
