/*
 * ftc-fmu native runtime: string parameters with a format (ftc_fmu/core/formats.py), read and
 * refused exactly as the Python block does: stage sets ("loe+bias") and rows of numbers.
 */
#include <ctype.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ftc_runtime.h"

#define FTC_MAX_TOKENS 32
#define FTC_SHOWN_LENGTH 80
#define FTC_TOKEN_SIZE 128

static size_t ftc_append(char *out, size_t size, size_t length, const char *text)
{
    int written;
    if (length >= size) return length;
    written = snprintf(out + length, size - length, "%s", text);
    if (written < 0) return length;
    return (length + (size_t)written < size) ? length + (size_t)written : size - 1;
}

void ftc_python_string_repr(const char *full, char *out, size_t size)
{
    char cut[FTC_SHOWN_LENGTH + 1];
    const char *text = full;
    if (strlen(full) > FTC_SHOWN_LENGTH) {   /* as formats.shown(): cut, '...' marks the cut */
        memcpy(cut, full, FTC_SHOWN_LENGTH - 3);
        memcpy(cut + FTC_SHOWN_LENGTH - 3, "...", 4);
        text = cut;
    }
    char quote = (strchr(text, '\'') != NULL && strchr(text, '"') == NULL) ? '"' : '\'';
    size_t length = 0;
    char piece[8];
    piece[0] = quote; piece[1] = '\0';
    length = ftc_append(out, size, length, piece);
    for (const unsigned char *c = (const unsigned char *)text; *c; ++c) {
        if (*c == '\\') snprintf(piece, sizeof piece, "\\\\");
        else if (*c == (unsigned char)quote) snprintf(piece, sizeof piece, "\\%c", quote);
        else if (*c == '\n') snprintf(piece, sizeof piece, "\\n");
        else if (*c == '\r') snprintf(piece, sizeof piece, "\\r");
        else if (*c == '\t') snprintf(piece, sizeof piece, "\\t");
        else if (*c < 0x20 || *c == 0x7f) snprintf(piece, sizeof piece, "\\x%02x", *c);
        else { piece[0] = (char)*c; piece[1] = '\0'; }
        length = ftc_append(out, size, length, piece);
    }
    piece[0] = quote; piece[1] = '\0';
    ftc_append(out, size, length, piece);
}

static int ftc_is_space(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v'; }

/* text without leading and trailing ASCII whitespace, into out */
static void ftc_strip(const char *begin, const char *end, char *out, size_t size)
{
    size_t n;
    while (begin < end && ftc_is_space(*begin)) ++begin;
    while (end > begin && ftc_is_space(end[-1])) --end;
    n = (size_t)(end - begin);
    if (n >= size) n = size - 1;
    memcpy(out, begin, n);
    out[n] = '\0';
}

/* ---------------------------------------------------------------------------- stage sets */
static int ftc_known_index(const ftc_stage_set *set, const char *name)
{
    for (int k = 0; k < set->n_names; ++k)
        if (strcmp(set->names[k], name) == 0) return k;
    return -1;
}

static int ftc_is_solo(const ftc_stage_set *set, const char *name)
{
    for (int k = 0; k < set->n_solo; ++k)
        if (strcmp(set->solo[k], name) == 0) return 1;
    return 0;
}

int ftc_stage_set_canonical(const ftc_stage_set *set, const char *where, const char *input, char *out, size_t size,
                            char *error, size_t error_size)
{
    char text[FTC_MESSAGE_SIZE], tokens[FTC_MAX_TOKENS][FTC_TOKEN_SIZE], shown[FTC_MESSAGE_SIZE], name[300];
    int n = 0, order[FTC_MAX_TOKENS];
    const char *start, *plus;
    size_t length;

    ftc_strip(input, input + strlen(input), text, sizeof text);
    for (int k = 0; k < set->n_aliases; ++k)
        if (strcmp(text, set->alias_from[k]) == 0) { snprintf(text, sizeof text, "%s", set->alias_to[k]); break; }
    start = text;
    for (;;) {
        plus = strchr(start, '+');
        if (n == FTC_MAX_TOKENS) break;
        ftc_strip(start, plus ? plus : start + strlen(start), tokens[n++], FTC_TOKEN_SIZE);
        if (!plus) break;
        start = plus + 1;
    }
    ftc_python_string_repr(text, shown, sizeof shown);
    length = (size_t)snprintf(error, error_size, "parameter %s = %s is not allowed: ", where, shown);
    if (length >= error_size) length = error_size - 1;
    if (n == 1 && (strcmp(tokens[0], "none") == 0 || ftc_is_solo(set, tokens[0]))) {
        snprintf(out, size, "%s", tokens[0]);
        return 1;
    }
    /* a name written twice: the smallest of them */
    {
        const char *repeated = NULL;
        for (int a = 0; a < n; ++a)
            for (int b = a + 1; b < n; ++b)
                if (strcmp(tokens[a], tokens[b]) == 0 && (repeated == NULL || strcmp(tokens[a], repeated) < 0))
                    repeated = tokens[a];
        if (repeated != NULL) {
            ftc_python_string_repr(repeated, name, sizeof name);
            snprintf(error + length, error_size - length, "%s appears twice; expected %s", name, set->allowed);
            return 0;
        }
    }
    {
        int first_unknown = -1, extra = 0;
        for (int a = 0; a < n; ++a) {
            if (ftc_known_index(set, tokens[a]) < 0) {
                if (first_unknown < 0) first_unknown = a;
                if (ftc_is_solo(set, tokens[a]) || strcmp(tokens[a], "none") == 0) extra = 1;
            }
        }
        if (first_unknown >= 0) {
            ftc_python_string_repr(tokens[first_unknown], name, sizeof name);
            snprintf(error + length, error_size - length, "unknown or misplaced effect %s%s; expected %s", name,
                     extra ? " (stand-alone effects cannot be combined)" : "", set->allowed);
            return 0;
        }
    }
    for (int g = 0; g < set->n_groups; ++g) {
        int chosen = 0;
        for (int a = 0; a < n; ++a)
            if (set->groups[ftc_known_index(set, tokens[a])] == g) ++chosen;
        if (chosen > 1) {
            size_t at = length;
            int written = 0;
            for (int a = 0; a < n; ++a) {
                if (set->groups[ftc_known_index(set, tokens[a])] != g) continue;
                ftc_python_string_repr(tokens[a], name, sizeof name);
                if (written++) at = ftc_append(error, error_size, at, " and ");
                at = ftc_append(error, error_size, at, name);
            }
            at = ftc_append(error, error_size, at, " exclude each other; expected ");
            ftc_append(error, error_size, at, set->allowed);
            return 0;
        }
    }
    for (int a = 0; a < n; ++a) order[a] = a;
    for (int a = 1; a < n; ++a)   /* stable insertion sort by group */
        for (int b = a; b > 0 && set->groups[ftc_known_index(set, tokens[order[b - 1]])] >
                                  set->groups[ftc_known_index(set, tokens[order[b]])]; --b) {
            int swap = order[b]; order[b] = order[b - 1]; order[b - 1] = swap;
        }
    length = 0;
    out[0] = '\0';
    for (int a = 0; a < n; ++a) {
        if (a) length = ftc_append(out, size, length, "+");
        length = ftc_append(out, size, length, tokens[order[a]]);
    }
    return 1;
}

/* ---------------------------------------------------------------------------- rows of numbers */
static int ftc_is_separator(char c) { return ftc_is_space(c) || c == ','; }

/* a decimal number with an optional exponent, the whole field: [+-]?(d+.?d*|.d+)([eE][+-]?d+)? */
static int ftc_is_number(const char *begin, const char *end)
{
    const char *c = begin;
    int digits = 0;
    if (c < end && (*c == '+' || *c == '-')) ++c;
    while (c < end && isdigit((unsigned char)*c)) { ++c; ++digits; }
    if (c < end && *c == '.') {
        ++c;
        while (c < end && isdigit((unsigned char)*c)) { ++c; ++digits; }
    }
    if (!digits) return 0;
    if (c < end && (*c == 'e' || *c == 'E')) {
        int exponent_digits = 0;
        ++c;
        if (c < end && (*c == '+' || *c == '-')) ++c;
        while (c < end && isdigit((unsigned char)*c)) { ++c; ++exponent_digits; }
        if (!exponent_digits) return 0;
    }
    return c == end;
}

/* Calls visit(row, column, value, context) for every number; returns the row count, or -1 when a
   field is not a number. lengths[r] (r < max_lengths) receives the length of row r. */
static int ftc_scan_rows(const char *text, int *lengths, int max_lengths,
                         void (*visit)(int, int, double, void *), void *context)
{
    int rows = 0;
    const char *chunk = text;
    for (;;) {
        const char *chunk_end = strchr(chunk, ';');
        const char *c = chunk;
        int fields = 0;
        if (chunk_end == NULL) chunk_end = chunk + strlen(chunk);
        while (c < chunk_end) {
            const char *field;
            while (c < chunk_end && ftc_is_separator(*c)) ++c;
            if (c >= chunk_end) break;
            field = c;
            while (c < chunk_end && !ftc_is_separator(*c)) ++c;
            if (!ftc_is_number(field, c)) return -1;
            if (visit != NULL) {
                char number[128];
                size_t n = (size_t)(c - field) < sizeof number - 1 ? (size_t)(c - field) : sizeof number - 1;
                memcpy(number, field, n);
                number[n] = '\0';
                visit(rows, fields, strtod(number, NULL), context);
            }
            ++fields;
        }
        if (fields > 0) {
            if (rows < max_lengths) lengths[rows] = fields;
            ++rows;
        }
        if (*chunk_end == '\0') break;
        chunk = chunk_end + 1;
    }
    return rows;
}

static void ftc_visit_finite(int row, int column, double value, void *context)
{
    (void)row; (void)column;
    if (!isfinite(value)) *(int *)context = 0;
}

static void ftc_visit_store(int row, int column, double value, void *context)
{
    ftc_numbers *numbers = (ftc_numbers *)context;
    numbers->cells[row * FTC_NUMBERS_MAX_COLUMNS + column] = value;
}

int ftc_parse_numbers(const ftc_variable *v, const char *where, const char *text, ftc_numbers *numbers,
                      char *error, size_t error_size)
{
    char shown[FTC_MESSAGE_SIZE];
    int lengths[FTC_NUMBERS_MAX_ROWS + 1];
    int rows, finite = 1;
    size_t length;
    ftc_python_string_repr(text, shown, sizeof shown);
    length = (size_t)snprintf(error, error_size, "parameter %s = %s is not allowed: expected %s ", where, shown,
                              v->numbers_what);
    if (length >= error_size) length = error_size - 1;
    if ((int)strlen(text) > v->numbers_max_length) {
        snprintf(error + length, error_size - length, "of at most %d characters", v->numbers_max_length);
        return 0;
    }
    rows = ftc_scan_rows(text, lengths, FTC_NUMBERS_MAX_ROWS + 1, NULL, NULL);
    if (rows < 0) {
        snprintf(error + length, error_size - length, "of numbers (rows separated by ';')");
        return 0;
    }
    if (rows < 1 || rows > v->numbers_max_rows) {
        snprintf(error + length, error_size - length, "with 1 to %d rows; it has %d", v->numbers_max_rows, rows);
        return 0;
    }
    ftc_scan_rows(text, lengths, FTC_NUMBERS_MAX_ROWS + 1, ftc_visit_finite, &finite);
    if (!finite) {
        snprintf(error + length, error_size - length, "of finite numbers");
        return 0;
    }
    for (int r = 1; r < rows; ++r) {
        if (lengths[r] != lengths[0]) {
            length = ftc_append(error, error_size, length, "with rows of equal length; row lengths are [");
            for (int k = 0; k < rows; ++k) {
                char number[24];
                snprintf(number, sizeof number, k ? ", %d" : "%d", lengths[k]);
                length = ftc_append(error, error_size, length, number);
            }
            ftc_append(error, error_size, length, "]");
            return 0;
        }
    }
    if (lengths[0] > v->numbers_max_columns) {
        snprintf(error + length, error_size - length, "with at most %d numbers per row", v->numbers_max_columns);
        return 0;
    }
    memset(numbers, 0, sizeof *numbers);
    ftc_scan_rows(text, lengths, FTC_NUMBERS_MAX_ROWS + 1, ftc_visit_store, numbers);
    numbers->rows = rows;
    numbers->columns = lengths[0];
    snprintf(numbers->text, sizeof numbers->text, "%s", text);
    error[length] = '\0';   /* what a failing check follows: "... is not allowed: expected <what> " */
    return 1;
}

double ftc_cell(const ftc_numbers *numbers, double row, double column)
{
    long i = (long)row, j = (long)column;
    if (i < 0 || j < 0 || i >= numbers->rows || j >= numbers->columns) return 0.0;
    return numbers->cells[i * FTC_NUMBERS_MAX_COLUMNS + j];
}
