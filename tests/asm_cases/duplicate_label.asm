        ORG     0
X:      NOP
X:      NOP
        END
;==== expected
error: {file}:3: Symbol 'X' multiply defined
