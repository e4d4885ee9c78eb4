/* fmuResourceLocation -> local path.
 *
 * FMI 2.0 passes the resource folder as a URI; hosts spell the same folder differently:
 *   file:/path, file:///path, file://localhost/path (RFC 8089), with %XX escapes (e.g. %20 for a space);
 *   on Windows file:///C:/path. A bare absolute path (no scheme), which some hosts pass, is taken as is.
 * Anything else (another scheme, another host, a broken or NUL escape) gives NULL: no local folder.
 */
#include <ctype.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2_glue.h"

static int hex_digit(int c) {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
}

static int starts_with_nocase(const char *s, const char *prefix) {
    for (; *prefix; ++s, ++prefix)
        if (tolower((unsigned char)*s) != tolower((unsigned char)*prefix)) return 0;
    return 1;
}

char *glue_strdup(const char *s) {
    size_t n = strlen(s) + 1;
    char *copy = (char *)malloc(n);
    if (copy != NULL) memcpy(copy, s, n);
    return copy;
}

char *glue_uri_to_path(const char *uri) {
    const char *p;
    char *out, *q;
    if (uri == NULL || *uri == '\0') return NULL;
    if (uri[0] == '/') return glue_strdup(uri);                 /* bare path */
    if (!starts_with_nocase(uri, "file:")) return NULL;    /* http:, relative paths, ... */
    p = uri + 5;
    if (p[0] == '/' && p[1] == '/') {                      /* an authority: empty or localhost only */
        p += 2;
        if (starts_with_nocase(p, "localhost/")) p += 9;
        else if (*p != '/') return NULL;                   /* file://host/...: not on this machine */
    }
    if (*p != '/') return NULL;                            /* file:relative is no absolute path */
    /* file:///C:/dir -> C:/dir (a drive letter needs no leading slash) */
    if (isalpha((unsigned char)p[1]) && (p[2] == ':' || p[2] == '|') && (p[3] == '/' || p[3] == '\0')) ++p;
    out = (char *)malloc(strlen(p) + 1);
    if (out == NULL) return NULL;
    for (q = out; *p; ++p) {
        if (*p == '%') {
            int hi = hex_digit((unsigned char)p[1]), lo = hi < 0 ? -1 : hex_digit((unsigned char)p[2]);
            if (hi < 0 || lo < 0 || (hi == 0 && lo == 0)) { free(out); return NULL; }  /* %zz, %4, %00 */
            *q++ = (char)(hi * 16 + lo);
            p += 2;
        } else if (*p == '?' || *p == '#') {
            break;                                         /* query / fragment: not part of the path */
        } else {
            *q++ = *p;
        }
    }
    *q = '\0';
    return out;
}
