/* respond.c — the viewer's responses: bodies copied into the response, JSON made safe to
 * send (what a request echoes back may hold any bytes), errors as {"error": "..."}. */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "handlers.h"

void rsv__respond(rsv_http_response *r, int status, const char *type, const void *body, size_t len)
{
    r->status = status;
    r->content_type = type;
    r->body = malloc(len ? len : 1);
    r->length = r->body ? len : 0;
    if (r->body && len)
        memcpy(r->body, body, len);
}

/* Length of the valid UTF-8 sequence at p (1 to 4), or 0 if there is none. */
static int utf8_sequence(const unsigned char *p)
{
    if (p[0] < 0x80)
        return 1;
    int n = p[0] >= 0xc2 && p[0] <= 0xdf   ? 2
            : p[0] >= 0xe0 && p[0] <= 0xef ? 3
            : p[0] >= 0xf0 && p[0] <= 0xf4 ? 4
                                           : 0;
    for (int k = 1; k < n; k++)
        if ((p[k] & 0xc0) != 0x80)
            return 0;
    if ((n == 3 && p[0] == 0xe0 && p[1] < 0xa0) || (n == 3 && p[0] == 0xed && p[1] >= 0xa0) ||
        (n == 4 && p[0] == 0xf0 && p[1] < 0x90) || (n == 4 && p[0] == 0xf4 && p[1] >= 0x90))
        return 0; /* overlong, surrogate, beyond U+10FFFF */
    return n;
}

/* Replaces each byte that is not part of valid UTF-8 with '?': requests may carry any bytes,
 * and what is echoed back in a JSON answer must still be valid JSON text. */
static void utf8_sanitize(char *text)
{
    for (unsigned char *p = (unsigned char *)text; *p;) {
        int n = utf8_sequence(p);
        if (n == 0)
            *p++ = '?';
        else
            p += n;
    }
}

void rsv__respond_json(rsv_http_response *r, int status, cJSON *json)
{
    char *text = json ? cJSON_PrintUnformatted(json) : NULL;
    if (text)
        utf8_sanitize(text);
    if (!text) {
        rsv__respond(r, 500, "application/json", "{\"error\":\"out of memory\"}", 25);
    } else {
        rsv__respond(r, status, "application/json", text, strlen(text));
        free(text);
    }
    cJSON_Delete(json);
}

int rsv__http_status(rsv_status st)
{
    switch (st) {
    case RSV_ERR_ARGUMENT:
    case RSV_ERR_FORMAT:
    case RSV_ERR_EMPTY: return 400;
    case RSV_ERR_UNSUPPORTED: return 503;
    default: return 500;
    }
}

void rsv__respond_error(rsv_http_response *r, int status, const char *fmt, ...)
{
    char msg[600];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    cJSON *j = cJSON_CreateObject();
    cJSON_AddStringToObject(j, "error", msg);
    rsv__respond_json(r, status, j);
}

void rsv_http_response_free(rsv_http_response *r)
{
    free(r->body);
    r->body = NULL;
    r->length = 0;
}
