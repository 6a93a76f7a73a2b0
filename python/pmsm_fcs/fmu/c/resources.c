/* The exporter's parameter values, read from resources/parameters.txt at instantiation.
 *
 * FMI 2.0 leaves it to the FMU to start every variable at its start value (an importer
 * need not set them), and one binary serves every export: so the values of the export
 * travel in this file, written by python/pmsm_fcs/fmu beside the same start values in
 * modelDescription.xml, and the GUID in it must be the one the importer passes. */
#include <ctype.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "pmsm_fcs_fmu.h"

#define PARAMETERS_FILE "parameters.txt"

/* `file:///a/b%20c` or `file:/a/b` -> `/a/b c` (and `C:/...` on Windows). */
static int uri_to_path(const char *uri, char *path, size_t n) {
    if (strncmp(uri, "file://", 7) == 0) {
        uri += 7;
        if (strncmp(uri, "localhost/", 10) == 0) uri += 9;
    } else if (strncmp(uri, "file:", 5) == 0) {
        uri += 5;
    } else {
        return -1;
    }
#if defined(_WIN32)
    if (uri[0] == '/' && isalpha((unsigned char)uri[1]) && uri[2] == ':') uri++;
#endif
    size_t k = 0;
    for (; *uri; uri++) {
        char c = *uri;
        if (c == '%' && isxdigit((unsigned char)uri[1]) && isxdigit((unsigned char)uri[2])) {
            char hex[3] = {uri[1], uri[2], 0};
            c = (char)strtol(hex, NULL, 16);
            uri += 2;
        }
        if (k + 1 >= n) return -1;
        path[k++] = c;
    }
    path[k] = 0;
    return 0;
}

static char *trim(char *s) {
    while (isspace((unsigned char)*s)) s++;
    char *end = s + strlen(s);
    while (end > s && isspace((unsigned char)end[-1])) *--end = 0;
    return s;
}

static int parameter_index(const char *name) {
    for (uint32_t vr = 0; vr < FMU_N_VARIABLES; vr++) {
        const PmsmFcsFmuVariable *v = pmsm_fcs_fmu_variable(vr);
        if (strcmp(v->causality, "parameter") == 0 && strcmp(v->name, name) == 0) return (int)vr;
    }
    return -1;
}

int fmu_read_parameters(const char *resource_uri, double values[FMU_N_VARIABLES],
                        char *guid, size_t n_guid, char *why, size_t n_why) {
    char path[4096];
    if (resource_uri == NULL || uri_to_path(resource_uri, path, sizeof path - 32) != 0) {
        snprintf(why, n_why, "fmuResourceLocation = '%s' is not allowed: expected a file: URI",
                 resource_uri ? resource_uri : "(null)");
        return -1;
    }
    size_t len = strlen(path);
    if (len > 0 && path[len - 1] != '/' && path[len - 1] != '\\') strcat(path, "/");
    strcat(path, PARAMETERS_FILE);
    FILE *f = fopen(path, "r");
    if (f == NULL) {
        snprintf(why, n_why, "%s cannot be read: the FMU's resources are missing", path);
        return -1;
    }
    char line[512];
    int seen[FMU_N_VARIABLES] = {0};
    int line_no = 0, ok = 0;
    guid[0] = 0;
    while (fgets(line, sizeof line, f) != NULL) {
        line_no++;
        char *s = trim(line);
        if (*s == 0 || *s == '#') continue;
        char *eq = strchr(s, '=');
        if (eq == NULL) goto bad_line;
        *eq = 0;
        char *name = trim(s), *value = trim(eq + 1);
        if (strcmp(name, "guid") == 0) {
            snprintf(guid, n_guid, "%s", value);
            continue;
        }
        int vr = parameter_index(name);
        char *end = NULL;
        double x = strtod(value, &end);
        if (vr < 0 || end == value || *end != 0) goto bad_line;
        values[vr] = x;
        seen[vr] = 1;
    }
    ok = 1;
bad_line:
    fclose(f);
    if (!ok) {
        snprintf(why, n_why, "%s line %d is not allowed: expected 'name = number' with the "
                 "name of a parameter", path, line_no);
        return -1;
    }
    for (uint32_t vr = 0; vr < FMU_N_VARIABLES; vr++) {
        if (strcmp(pmsm_fcs_fmu_variable(vr)->causality, "parameter") == 0 && !seen[vr]) {
            snprintf(why, n_why, "%s names no value for parameter %s", path,
                     pmsm_fcs_fmu_variable(vr)->name);
            return -1;
        }
    }
    if (guid[0] == 0) {
        snprintf(why, n_why, "%s names no guid", path);
        return -1;
    }
    return 0;
}
