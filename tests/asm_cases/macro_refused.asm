        ORG     0
TWICE   MACRO
        NOP
        ENDM
        END
;==== expected
error: {file}:2: MACRO is not supported (the range guard reads plain statements only)
