/* fq_core_unity.c - compiles the controller core and the generated functions it calls into this app.
 *
 * The firmware's Kbuild compiles only files inside the app folder, so this file includes the repository's C
 * (firmware_shim/core and generated_c; the Makefile puts both folders on the include path for their headers).
 * Only the generated functions the core calls are included; a missing one is a link error. */
#include "../../core/fq_controller.c"
#include "../../../generated_c/fq_ctc_torque.c"
#include "../../../generated_c/fq_drag_accel.c"
#include "../../../generated_c/fq_flat_map_full.c"
#include "../../../generated_c/fq_position_law.c"
#include "../../../generated_c/fq_quat_mul.c"
