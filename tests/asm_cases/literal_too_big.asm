        ORG     0
        LXI     H,70000
        END
;==== expected
error: {file}:2: number 70000 does not fit in 16 bits
