/* sg_codec.h - quantization of lobes into the encodings of
 * shaders/svdag_sg.h (the writer's side of spec/sg-draft.md), and the C
 * build of that header's decoder and evaluation. C11, shared by the C++
 * parts of svdag_sg through this interface. */
#ifndef SVDAG_SG_CODEC_H
#define SVDAG_SG_CODEC_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Bytes per lobe of an encoding (0: unknown). */
uint32_t svdag_sg_codec_lobe_bytes(uint32_t encoding);

/* Writes one lobe (unit axis, sharpness > 0, amplitude: 3 channels, or 1
 * for MONO8) in `encoding` at out (svdag_sg_codec_lobe_bytes bytes). Values
 * outside an encoding's range are clamped: sharpness to [0.25, 4096] in
 * RGB8/MONO8 and to the half range in RGB12, amplitudes to [0, max]. The
 * axis code is the one of the four nearest whose decoded direction is
 * closest to the axis. */
void svdag_sg_codec_encode_lobe(uint32_t encoding, const float axis[3], float sharpness,
                                const float *amplitude, uint8_t *out);

/* Decodes one lobe with svdag_sg.h: axis, sharpness, amplitude r g b. */
void svdag_sg_codec_decode_lobe(uint32_t encoding, const uint8_t *lobe, float out_axis[3],
                                float *out_sharpness, float out_amplitude[3]);

/* svdag_sg_eval of svdag_sg.h over one element of lobe_count lobes. */
void svdag_sg_codec_eval(uint32_t encoding, const uint8_t *element, uint32_t lobe_count,
                         const float direction[3], float out_rgb[3]);

/* IEEE binary16, round to nearest even (values beyond the range: +-inf
 * clamped to the largest finite half, 65504), and back. */
uint16_t svdag_sg_codec_half(float value);
float svdag_sg_codec_half_value(uint16_t half);

/* Shared-exponent RGB9E5 (svdag_sg.h): non-negative channels, clamped to
 * [0, 65408]. */
uint32_t svdag_sg_codec_rgb9e5(const float rgb[3]);

#ifdef __cplusplus
}
#endif
#endif
