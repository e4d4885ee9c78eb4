/* What the C test hosts read of an unpacked FMU: one attribute of its modelDescription.xml (the FMI 2.0 guid,
 * the FMI 3.0 instantiationToken), without an XML library: the hosts only need the value to instantiate. */
#ifndef HOST_MODEL_DESCRIPTION_H
#define HOST_MODEL_DESCRIPTION_H

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* The value of the first ` attribute="..."` in folder/modelDescription.xml (malloc'ed), or NULL. */
static char *model_description_attribute(const char *folder, const char *attribute) {
    char path[4096], key[64], *text, *start, *end;
    long size;
    FILE *fp;
    snprintf(key, sizeof key, " %s=\"", attribute);
    snprintf(path, sizeof path, "%s/modelDescription.xml", folder);
    fp = fopen(path, "rb");
    if (!fp) return NULL;
    fseek(fp, 0, SEEK_END);
    size = ftell(fp);
    rewind(fp);
    text = calloc(1, (size_t)size + 1);
    if (!text || fread(text, 1, (size_t)size, fp) != (size_t)size) { fclose(fp); free(text); return NULL; }
    fclose(fp);
    start = strstr(text, key);
    end = start ? strchr(start + strlen(key), '"') : NULL;
    if (!end) { free(text); return NULL; }
    *end = '\0';
    memmove(text, start + strlen(key), strlen(start + strlen(key)) + 1);
    return text;
}

#endif
