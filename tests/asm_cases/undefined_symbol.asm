        ORG     0
        NOP
        JMP     NOWHERE
        END
;==== expected
error: {file}:3: Undefined symbol 'NOWHERE'
