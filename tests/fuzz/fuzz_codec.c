/* libFuzzer harness: the codec generated from can_protocol/owmr.dbc
 * (build/gen/owmr.c), through the round-trip checks cantools generates with
 * --generate-fuzzer: for every message, unpack the input, pack it, unpack
 * the packed bytes again and pack once more; the two unpacked messages and
 * the two packed frames must be equal, and a first pack after a successful
 * unpack must not fail (each check traps). The generated entry point is
 * renamed to owmr_codec_roundtrip (tests/fuzz/fuzz.mk) so this harness can
 * keep its inputs to what a CAN frame holds: the generated checks declare
 * arrays of the input's length, which must not be 0. The input is libFuzzer's
 * exact-size copy, so an unpack that reads past a frame's bytes is an
 * AddressSanitizer report. */
#include <stddef.h>
#include <stdint.h>

#define CODEC_INPUT_MAX 64u

int owmr_codec_roundtrip(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size == 0u || size > CODEC_INPUT_MAX) {
        return 0;
    }
    return owmr_codec_roundtrip(data, size);
}
