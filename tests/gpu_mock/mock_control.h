/* mock_control.h — what a test can ask of the host emulation of the CUDA runtime
 * (cuda_mock.cpp), which a test links instead of a GPU. */
#ifndef RSV_MOCK_CONTROL_H
#define RSV_MOCK_CONTROL_H

#include <stddef.h>

/* The devices the emulated driver reports (1 unless set; 0: the runtime's "no CUDA-capable
 * device", -1: its "driver version is insufficient"). Set it before the first probe: the
 * library probes once a process. */
void rsv__mock_set_devices(int count);

/* The k-th checked runtime call from now fails (an allocation with "out of memory", a
 * launch as a failed kernel, any other call as an unspecified failure); 0: none fails. */
void rsv__mock_fail_call(long k);

/* The checked runtime calls made so far (launches included; teardown not). */
long rsv__mock_calls(void);

/* The name of the last call made to fail ("" if none), as the backend's message must give it. */
const char *rsv__mock_failed_call(void);

/* Bytes copied from the host to the device so far. */
size_t rsv__mock_h2d_bytes(void);

/* Kernel launches so far. */
long rsv__mock_launches(void);

/* Device allocations, streams and events alive now. */
size_t rsv__mock_live(void);

/* Misuses found so far: a copy, set or atomic outside the device allocation it addresses,
 * a scene pointer that is not device memory, a host pointer left in the scene. The last
 * one's description goes to last (may be NULL). */
long rsv__mock_violations(char *last, size_t size);

/* The ray mask the last launch read (its tiles, a byte each), or 0 and NULL if it had none
 * (every ray live). Valid until the next launch. */
size_t rsv__mock_last_mask(const unsigned char **mask);

/* From now on, byte `byte` of every copy from the device that long has a bit flipped (a
 * kernel that computes a wrong pixel); -1: none. */
void rsv__mock_corrupt_output(long byte);

/* Frees the emulation's own bookkeeping (at the end of a test). */
void rsv__mock_free(void);

#endif
