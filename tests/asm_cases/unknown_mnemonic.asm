        ORG     0
        LD      A,B
        END
;==== expected
error: {file}:2: Unknown instruction or directive: LD (a Z80 instruction: .Z80 assembles Z80 mnemonics)
