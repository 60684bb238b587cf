/* The generated model a test harness is compiled against: -DMODEL=<prefix> -DPFX=<PREFIX> name it,
 * F(rhs) is <prefix>_rhs and M(NX) is <PREFIX>_NX. */
#ifndef HARNESS_MODEL_H
#define HARNESS_MODEL_H
#define CAT_(a, b) a##b
#define CAT(a, b) CAT_(a, b)
#define STR_(a) #a
#define STR(a) STR_(a)
#include STR(MODEL.h)
#define F(name) CAT(MODEL, CAT(_, name))
#define M(name) CAT(PFX, CAT(_, name))
#endif
