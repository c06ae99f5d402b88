/*
 * ftc-fmu native runtime: messages written exactly as the Python FMU writes them.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ftc_runtime.h"

void ftc_python_repr(double value, int integer, char *out, size_t size)
{
    char digits[40];
    int precision, exponent, n_digits, i;
    const char *mantissa;
    char *e;
    char sign[2] = {0, 0};
    char buffer[64];
    size_t length = 0;

    if (integer && isfinite(value) && ftc_libm_fabs(value) < 9007199254740992.0 && value == ftc_libm_floor(value)) {
        snprintf(out, size, "%.0f", value);
        return;
    }
    if (isnan(value)) { snprintf(out, size, "nan"); return; }
    if (isinf(value)) { snprintf(out, size, value > 0 ? "inf" : "-inf"); return; }
    if (value == 0.0) { snprintf(out, size, signbit(value) ? "-0.0" : "0.0"); return; }

    /* the shortest digit string that reads back as the same double */
    for (precision = 1; precision <= 17; ++precision) {
        snprintf(buffer, sizeof buffer, "%.*e", precision - 1, value);
        if (strtod(buffer, NULL) == value) break;
    }
    mantissa = buffer;
    if (*mantissa == '-') { sign[0] = '-'; ++mantissa; }
    e = strchr(buffer, 'e');
    exponent = atoi(e + 1);
    n_digits = 0;
    for (const char *c = mantissa; c < e; ++c)
        if (*c >= '0' && *c <= '9') digits[n_digits++] = *c;
    while (n_digits > 1 && digits[n_digits - 1] == '0') --n_digits;   /* %.*e may pad */
    digits[n_digits] = '\0';

    length += (size_t)snprintf(out + length, size - length, "%s", sign);
    if (exponent < -4 || exponent >= 16) {   /* Python's repr switches to exponent notation */
        length += (size_t)snprintf(out + length, size - length, "%c", digits[0]);
        if (n_digits > 1) length += (size_t)snprintf(out + length, size - length, ".%s", digits + 1);
        snprintf(out + length, size - length, "e%c%02d", exponent < 0 ? '-' : '+', abs(exponent));
    } else if (exponent < 0) {
        length += (size_t)snprintf(out + length, size - length, "0.");
        for (i = 0; i < -exponent - 1; ++i) length += (size_t)snprintf(out + length, size - length, "0");
        snprintf(out + length, size - length, "%s", digits);
    } else {
        for (i = 0; i <= exponent; ++i)
            length += (size_t)snprintf(out + length, size - length, "%c", i < n_digits ? digits[i] : '0');
        if (n_digits > exponent + 1) snprintf(out + length, size - length, ".%s", digits + exponent + 1);
        else snprintf(out + length, size - length, ".0");
    }
}

void ftc_message_begin(ftc_instance *inst)
{
    inst->message[0] = '\0';
    inst->message_length = 0;
}

void ftc_message_text(ftc_instance *inst, const char *text)
{
    size_t room = sizeof inst->message - inst->message_length;
    int written = snprintf(inst->message + inst->message_length, room, "%s", text);
    if (written > 0) inst->message_length += (size_t)written < room ? (size_t)written : room - 1;
}

void ftc_message_number(ftc_instance *inst, double value, const char *printf_format)
{
    char text[64];
    snprintf(text, sizeof text, printf_format, value);
    ftc_message_text(inst, text);
}

void ftc_message_repr(ftc_instance *inst, double value, int integer)
{
    char text[64];
    ftc_python_repr(value, integer, text, sizeof text);
    ftc_message_text(inst, text);
}

void ftc_message_string(ftc_instance *inst, const char *text, int quoted)
{
    char shown[FTC_MESSAGE_SIZE];
    if (!quoted) {
        ftc_message_text(inst, text);
        return;
    }
    ftc_python_string_repr(text, shown, sizeof shown);
    ftc_message_text(inst, shown);
}

int ftc_kernel_failure(ftc_instance *inst, const char *error)
{
    inst->failed_error = error;
    return 1;
}
