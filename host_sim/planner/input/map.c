/* ROS map_server maps: the YAML description (libyaml), PGM and PNG images
 * (libpng), and PNG output of a grid with a path. */
#define _POSIX_C_SOURCE 200809L
#include "owmr_input/map.h"

#include <errno.h>
#include <math.h>
#include <png.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <yaml.h>

#include "input_internal.h"

/* ---- images: 8-bit grey (+ alpha) rows, top row first ---------------------- */

typedef struct {
    int32_t w, h;
    uint8_t *grey;  /* w*h */
    uint8_t *alpha; /* w*h or NULL */
} image_t;

static void image_free(image_t *im)
{
    free(im->grey);
    free(im->alpha);
    memset(im, 0, sizeof *im);
}

/* Reads one whitespace-separated PNM header token, skipping comments. */
static int pnm_token(FILE *f, char *buf, size_t len)
{
    int c;
    size_t n = 0;
    for (;;) {
        c = fgetc(f);
        if (c == '#') {
            while (c != EOF && c != '\n') {
                c = fgetc(f);
            }
        }
        if (c == EOF) {
            return PLAN_EMAP;
        }
        if (c != ' ' && c != '\t' && c != '\n' && c != '\r' && c != '#') {
            break;
        }
    }
    while (c != EOF && c != ' ' && c != '\t' && c != '\n' && c != '\r') {
        if (n + 1 >= len) {
            return PLAN_EMAP;
        }
        buf[n++] = (char)c;
        c = fgetc(f);
    }
    buf[n] = '\0';
    return PLAN_OK; /* the single whitespace after the token is consumed */
}

static int parse_dim(const char *s, long max, long *v)
{
    char *end;
    errno = 0;
    long x = strtol(s, &end, 10);
    if (errno != 0 || end == s || *end != '\0' || x <= 0 || x > max) {
        return PLAN_EMAP;
    }
    *v = x;
    return PLAN_OK;
}

/* The budget is checked from the header's width and height, before any pixel
 * memory is allocated or any pixel decoded. */
static int over_budget(const char *path, uint64_t w, uint64_t h, size_t max_cells, char *err)
{
    if (w * h <= (uint64_t)max_cells) {
        return PLAN_OK;
    }
    plan_set_detail(err,
                    "%s: image %llux%llu has %llu cells, more than the budget of %zu "
                    "(--max-cells raises it, up to %ld)",
                    path, (unsigned long long)w, (unsigned long long)h, (unsigned long long)(w * h),
                    max_cells, (long)GRID_MAX_CELLS);
    return PLAN_ENOMEM;
}

static int read_pgm(FILE *f, const char *path, size_t max_cells, image_t *im, char *err)
{
    char tok[32];
    long w, h, maxval;
    if (pnm_token(f, tok, sizeof tok) || strcmp(tok, "P5") != 0) {
        plan_set_detail(err, "%s: not a binary PGM (P5) image", path);
        return PLAN_EMAP;
    }
    if (pnm_token(f, tok, sizeof tok) || parse_dim(tok, 1L << 20, &w) ||
        pnm_token(f, tok, sizeof tok) || parse_dim(tok, 1L << 20, &h) ||
        pnm_token(f, tok, sizeof tok) || parse_dim(tok, 65535, &maxval)) {
        plan_set_detail(err, "%s: malformed PGM header (width, height, maxval)", path);
        return PLAN_EMAP;
    }
    if (over_budget(path, (uint64_t)w, (uint64_t)h, max_cells, err) != PLAN_OK) {
        return PLAN_ENOMEM;
    }
    const size_t n = (size_t)w * (size_t)h, bpp = maxval > 255 ? 2 : 1;
    uint8_t *raw = malloc(n * bpp);
    im->grey = malloc(n);
    if (raw == NULL || im->grey == NULL) {
        free(raw);
        image_free(im);
        plan_set_detail(err, "%s: out of memory for a %ldx%ld image", path, w, h);
        return PLAN_ENOMEM;
    }
    if (fread(raw, bpp, n, f) != n) {
        free(raw);
        image_free(im);
        plan_set_detail(err, "%s: PGM pixel data truncated (expected %ldx%ld pixels)", path, w, h);
        return PLAN_EMAP;
    }
    for (size_t i = 0; i < n; i++) {
        unsigned v = bpp == 2 ? (unsigned)raw[2 * i] << 8 | raw[2 * i + 1] : raw[i];
        if (v > (unsigned)maxval) {
            v = (unsigned)maxval;
        }
        im->grey[i] = (uint8_t)((v * 255u + (unsigned)maxval / 2u) / (unsigned)maxval);
    }
    free(raw);
    im->w = (int32_t)w;
    im->h = (int32_t)h;
    return PLAN_OK;
}

typedef struct {
    char *err;
    const char *path;
} png_ctx_t;

static void png_on_error(png_structp png, png_const_charp msg)
{
    png_ctx_t *ctx = png_get_error_ptr(png);
    plan_set_detail(ctx->err, "%s: PNG error: %s", ctx->path, msg);
    png_longjmp(png, 1);
}

static void png_on_warning(png_structp png, png_const_charp msg)
{
    (void)png;
    (void)msg;
}

static int read_png(FILE *f, const char *path, size_t max_cells, image_t *im, char *err)
{
    png_ctx_t ctx = {err, path};
    png_structp png =
        png_create_read_struct(PNG_LIBPNG_VER_STRING, &ctx, png_on_error, png_on_warning);
    png_infop info = png ? png_create_info_struct(png) : NULL;
    /* Locals changed after setjmp are volatile. */
    uint8_t *volatile rgba = NULL;
    png_bytep *volatile rows = NULL;
    if (png == NULL || info == NULL) {
        png_destroy_read_struct(&png, &info, NULL);
        plan_set_detail(err, "%s: out of memory for the PNG reader", path);
        return PLAN_ENOMEM;
    }
    if (setjmp(png_jmpbuf(png))) {
        png_destroy_read_struct(&png, &info, NULL);
        free(rgba);
        free(rows);
        image_free(im);
        return PLAN_EMAP;
    }
    png_init_io(png, f);
    png_set_user_limits(png, 1u << 20, 1u << 20);
    png_read_info(png, info);
    const png_uint_32 w = png_get_image_width(png, info), h = png_get_image_height(png, info);
    if (over_budget(path, w, h, max_cells, err) != PLAN_OK) {
        png_destroy_read_struct(&png, &info, NULL);
        return PLAN_ENOMEM;
    }
    /* Everything becomes 8-bit RGBA. */
    png_set_expand(png);
    png_set_strip_16(png);
    png_set_gray_to_rgb(png);
    png_set_add_alpha(png, 0xff, PNG_FILLER_AFTER);
    png_set_interlace_handling(png);
    png_read_update_info(png, info);
    const size_t n = (size_t)w * h;
    rgba = malloc(n * 4);
    rows = malloc(h * sizeof *rows);
    im->grey = malloc(n);
    im->alpha = malloc(n);
    if (rgba == NULL || rows == NULL || im->grey == NULL || im->alpha == NULL) {
        png_error(png, "out of memory");
    }
    for (png_uint_32 y = 0; y < h; y++) {
        rows[y] = rgba + (size_t)y * w * 4;
    }
    png_read_image(png, rows);
    png_read_end(png, NULL);
    for (size_t i = 0; i < n; i++) {
        const uint8_t *px = rgba + 4 * i;
        im->grey[i] = (uint8_t)(((unsigned)px[0] + px[1] + px[2] + 1u) / 3u);
        im->alpha[i] = px[3];
    }
    png_destroy_read_struct(&png, &info, NULL);
    free(rgba);
    free(rows);
    im->w = (int32_t)w;
    im->h = (int32_t)h;
    return PLAN_OK;
}

int map_load_image(const char *image_path, double occupied_thresh, double free_thresh, int negate,
                   grid_t *g, char err[PLAN_DETAIL_LEN])
{
    return map_load_image_budget(image_path, occupied_thresh, free_thresh, negate,
                                 MAP_MAX_CELLS_DEFAULT, g, err);
}

int map_load_image_budget(const char *image_path, double occupied_thresh, double free_thresh,
                          int negate, size_t max_cells, grid_t *g, char err[PLAN_DETAIL_LEN])
{
    if (g != NULL) {
        memset(g, 0, sizeof *g);
    }
    if (image_path == NULL || g == NULL) {
        plan_set_detail(err, "no image given");
        return PLAN_EINVAL;
    }
    if (max_cells < 1u || max_cells > (size_t)GRID_MAX_CELLS) {
        plan_set_detail(err, "cell budget %zu is outside 1 .. %ld", max_cells,
                        (long)GRID_MAX_CELLS);
        return PLAN_EINVAL;
    }
    if (!(occupied_thresh >= 0.0 && occupied_thresh <= 1.0 && free_thresh >= 0.0 &&
          free_thresh <= 1.0 && free_thresh <= occupied_thresh)) {
        plan_set_detail(err, "%s: thresholds must satisfy 0 <= free_thresh <= occupied_thresh <= 1",
                        image_path);
        return PLAN_EMAP;
    }
    const char *why = "";
    FILE *f = input_open_regular(image_path, &why);
    if (f == NULL) {
        plan_set_detail(err, "%s: cannot open map image: %s", image_path, why);
        return PLAN_EMAP;
    }
    unsigned char magic[8] = {0};
    size_t got = fread(magic, 1, sizeof magic, f);
    rewind(f);
    image_t im = {0};
    int rc;
    if (got == 8 && png_sig_cmp(magic, 0, 8) == 0) {
        rc = read_png(f, image_path, max_cells, &im, err);
    } else if (got >= 2 && magic[0] == 'P' && magic[1] == '5') {
        rc = read_pgm(f, image_path, max_cells, &im, err);
    } else {
        plan_set_detail(err, "%s: unsupported map image (binary PGM P5 or PNG expected)",
                        image_path);
        rc = PLAN_EMAP;
    }
    fclose(f);
    if (rc != PLAN_OK) {
        return rc;
    }
    rc = grid_init(g, im.w, im.h, 1.0, 0.0, 0.0);
    if (rc != PLAN_OK) {
        image_free(&im);
        plan_set_detail(err, "%s: out of memory for the grid", image_path);
        return rc;
    }
    for (int32_t r = 0; r < im.h; r++) {
        const int32_t y = im.h - 1 - r; /* image top row is the map's top */
        for (int32_t x = 0; x < im.w; x++) {
            const size_t i = (size_t)r * im.w + x;
            const double v = im.grey[i] / 255.0;
            const double p = negate ? v : 1.0 - v;
            int blocked;
            if (im.alpha != NULL && im.alpha[i] == 0) {
                blocked = 1; /* transparent: unknown */
            } else if (p > occupied_thresh) {
                blocked = 1;
            } else if (p < free_thresh) {
                blocked = 0;
            } else {
                blocked = 1; /* unknown */
            }
            g->cells[(size_t)y * im.w + x] = (uint8_t)blocked;
        }
    }
    image_free(&im);
    return PLAN_OK;
}

/* ---- YAML ------------------------------------------------------------------- */

static int scalar_double(const yaml_node_t *n, double *v)
{
    if (n == NULL || n->type != YAML_SCALAR_NODE) {
        return PLAN_EMAP;
    }
    const char *s = (const char *)n->data.scalar.value;
    char *end;
    errno = 0;
    double x = strtod(s, &end);
    while (end != s && (*end == ' ' || *end == '\t')) {
        end++;
    }
    if (errno != 0 || end == s || *end != '\0' || !isfinite(x)) {
        return PLAN_EMAP;
    }
    *v = x;
    return PLAN_OK;
}

static int scalar_bool(const yaml_node_t *n, int *v)
{
    if (n == NULL || n->type != YAML_SCALAR_NODE) {
        return PLAN_EMAP;
    }
    const char *s = (const char *)n->data.scalar.value;
    if (!strcmp(s, "0") || !strcasecmp(s, "false") || !strcasecmp(s, "no")) {
        *v = 0;
    } else if (!strcmp(s, "1") || !strcasecmp(s, "true") || !strcasecmp(s, "yes")) {
        *v = 1;
    } else {
        return PLAN_EMAP;
    }
    return PLAN_OK;
}

int map_load(const char *yaml_path, grid_t *g, char err[PLAN_DETAIL_LEN])
{
    return map_load_budget(yaml_path, MAP_MAX_CELLS_DEFAULT, g, err);
}

int map_load_budget(const char *yaml_path, size_t max_cells, grid_t *g, char err[PLAN_DETAIL_LEN])
{
    if (g != NULL) {
        memset(g, 0, sizeof *g);
    }
    if (yaml_path == NULL || g == NULL) {
        plan_set_detail(err, "no map given");
        return PLAN_EINVAL;
    }
    const char *why = "";
    FILE *f = input_open_regular(yaml_path, &why);
    if (f == NULL) {
        plan_set_detail(err, "%s: cannot open map YAML: %s", yaml_path, why);
        return PLAN_EMAP;
    }
    yaml_parser_t parser;
    yaml_document_t doc;
    if (!yaml_parser_initialize(&parser)) {
        fclose(f);
        plan_set_detail(err, "%s: out of memory for the YAML parser", yaml_path);
        return PLAN_ENOMEM;
    }
    yaml_parser_set_input_file(&parser, f);
    if (!yaml_parser_load(&parser, &doc)) {
        plan_set_detail(err, "%s: YAML syntax error at line %zu: %s", yaml_path,
                        parser.problem_mark.line + 1, parser.problem ? parser.problem : "unknown");
        yaml_parser_delete(&parser);
        fclose(f);
        return PLAN_EMAP;
    }
    yaml_parser_delete(&parser);
    fclose(f);

    int rc = PLAN_EMAP;
    const yaml_node_t *root = yaml_document_get_root_node(&doc);
    const yaml_node_t *image = NULL, *res = NULL, *origin = NULL, *occ = NULL, *fre = NULL,
                      *neg = NULL;
    if (root == NULL || root->type != YAML_MAPPING_NODE) {
        plan_set_detail(err, "%s: map YAML must be a mapping with image, resolution, origin, ...",
                        yaml_path);
        goto out;
    }
    for (yaml_node_pair_t *pr = root->data.mapping.pairs.start; pr < root->data.mapping.pairs.top;
         pr++) {
        const yaml_node_t *k = yaml_document_get_node(&doc, pr->key);
        const yaml_node_t *v = yaml_document_get_node(&doc, pr->value);
        if (k == NULL || k->type != YAML_SCALAR_NODE) {
            continue;
        }
        const char *key = (const char *)k->data.scalar.value;
        if (!strcmp(key, "image")) {
            image = v;
        } else if (!strcmp(key, "resolution")) {
            res = v;
        } else if (!strcmp(key, "origin")) {
            origin = v;
        } else if (!strcmp(key, "occupied_thresh")) {
            occ = v;
        } else if (!strcmp(key, "free_thresh")) {
            fre = v;
        } else if (!strcmp(key, "negate")) {
            neg = v;
        }
    }
    double resolution, ox, oy, oyaw, occupied_thresh, free_thresh;
    int negate;
    if (image == NULL || image->type != YAML_SCALAR_NODE || image->data.scalar.length == 0) {
        plan_set_detail(err, "%s: missing or empty key 'image'", yaml_path);
        goto out;
    }
    if (scalar_double(res, &resolution) || resolution <= 0.0) {
        plan_set_detail(err, "%s: 'resolution' must be a positive number (metres per pixel)",
                        yaml_path);
        goto out;
    }
    if (origin == NULL || origin->type != YAML_SEQUENCE_NODE ||
        origin->data.sequence.items.top - origin->data.sequence.items.start != 3 ||
        scalar_double(yaml_document_get_node(&doc, origin->data.sequence.items.start[0]), &ox) ||
        scalar_double(yaml_document_get_node(&doc, origin->data.sequence.items.start[1]), &oy) ||
        scalar_double(yaml_document_get_node(&doc, origin->data.sequence.items.start[2]), &oyaw)) {
        plan_set_detail(err, "%s: 'origin' must be a list [x, y, yaw] of numbers", yaml_path);
        goto out;
    }
    if (oyaw != 0.0) {
        plan_set_detail(err, "%s: origin yaw %g is not supported (only 0)", yaml_path, oyaw);
        goto out;
    }
    if (scalar_double(occ, &occupied_thresh) || scalar_double(fre, &free_thresh)) {
        plan_set_detail(err, "%s: 'occupied_thresh' and 'free_thresh' must be numbers", yaml_path);
        goto out;
    }
    negate = 0;
    if (neg != NULL && scalar_bool(neg, &negate)) {
        plan_set_detail(err, "%s: 'negate' must be 0 or 1", yaml_path);
        goto out;
    }
    {
        /* The image path is relative to the YAML file's folder. */
        const char *img = (const char *)image->data.scalar.value;
        char path[4096];
        const char *slash = strrchr(yaml_path, '/');
        if (img[0] == '/' || slash == NULL) {
            snprintf(path, sizeof path, "%s", img);
        } else {
            snprintf(path, sizeof path, "%.*s/%s", (int)(slash - yaml_path), yaml_path, img);
        }
        rc = map_load_image_budget(path, occupied_thresh, free_thresh, negate, max_cells, g, err);
        if (rc == PLAN_OK) {
            g->resolution = resolution;
            g->origin_x = ox;
            g->origin_y = oy;
        }
    }
out:
    yaml_document_delete(&doc);
    return rc;
}

/* ---- PNG output ---------------------------------------------------------------- */

int map_write_png(const char *png_path, const grid_t *g, const uint8_t *overlay,
                  char err[PLAN_DETAIL_LEN])
{
    static const uint8_t colour[5][3] = {
        {255, 255, 255}, {170, 170, 170}, {220, 0, 0}, {0, 170, 0}, {0, 0, 230}};
    if (png_path == NULL || g == NULL || g->cells == NULL) {
        plan_set_detail(err, "no grid or file name to draw");
        return PLAN_EINVAL;
    }
    FILE *f = fopen(png_path, "wb");
    if (f == NULL) {
        plan_set_detail(err, "%s: cannot write PNG: %s", png_path, strerror(errno));
        return PLAN_EMAP;
    }
    png_ctx_t ctx = {err, png_path};
    png_structp png =
        png_create_write_struct(PNG_LIBPNG_VER_STRING, &ctx, png_on_error, png_on_warning);
    png_infop info = png ? png_create_info_struct(png) : NULL;
    uint8_t *volatile row = NULL;
    if (png == NULL || info == NULL) {
        png_destroy_write_struct(&png, &info);
        fclose(f);
        plan_set_detail(err, "%s: out of memory for the PNG writer", png_path);
        return PLAN_ENOMEM;
    }
    if (setjmp(png_jmpbuf(png))) {
        png_destroy_write_struct(&png, &info);
        free(row);
        fclose(f);
        return PLAN_EMAP;
    }
    png_init_io(png, f);
    png_set_IHDR(png, info, (png_uint_32)g->width, (png_uint_32)g->height, 8, PNG_COLOR_TYPE_RGB,
                 PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    png_write_info(png, info);
    row = malloc((size_t)g->width * 3);
    if (row == NULL) {
        png_error(png, "out of memory");
    }
    for (int32_t r = 0; r < g->height; r++) {
        const int32_t y = g->height - 1 - r;
        for (int32_t x = 0; x < g->width; x++) {
            const size_t i = (size_t)y * g->width + x;
            unsigned c = overlay != NULL && overlay[i] <= 4 ? overlay[i] : 0;
            const uint8_t *rgb = colour[c];
            uint8_t black[3] = {0, 0, 0};
            if (c == 0 && g->cells[i]) {
                rgb = black;
            }
            memcpy(row + 3 * (size_t)x, rgb, 3);
        }
        png_write_row(png, row);
    }
    png_write_end(png, NULL);
    png_destroy_write_struct(&png, &info);
    free(row);
    if (fclose(f) != 0) {
        plan_set_detail(err, "%s: write failed", png_path);
        return PLAN_EMAP;
    }
    return PLAN_OK;
}
