/* Thin CPython binding over the generated CasADi functions: numpy buffers in, numpy arrays out,
 * no CasADi runtime on the call path.  The function table SPECS is generated (rrarm_module_table.h, rrarm_module_names.h);
 * this file is the fixed part, copied verbatim by `make derive`.
 *
 * Every entry point F(a0, a1, ...) evaluates one state; F_batch(a0, a1, ...) evaluates N states
 * stacked along a leading axis (the physical-parameter vector p is shared by all of them).
 * Bad input raises ValueError naming the argument: wrong shape, NaN or Inf. */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
/* RRARM_DYNAMICS_HEADER and RRARM_MODULE_NAME are defined by the generated table. */
#include "rrarm_module_names.h"
#define NPY_NO_DEPRECATED_API NPY_1_7_API_VERSION
#include <numpy/arrayobject.h>
#include <math.h>
#include RRARM_DYNAMICS_HEADER

#define MAX_ARGS 8
typedef int (*casadi_fn)(const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w, int mem);
typedef struct {
  const char* name;
  casadi_fn fn;
  casadi_fn sc;              /* trig-free twin fn_sc(q, sin q, cos q, rest...) for batches, or NULL */
  int n_in;
  const char* in_names[MAX_ARGS];
  int in_nnz[MAX_ARGS];
  int in_shared[MAX_ARGS];   /* 1: same value for every state of a batch (p) */
  int out_rows, out_cols;
} spec_t;

#include "rrarm_module_table.h"

/* sin and cos of n angles at once.  With RRARM_USE_MVEC (glibc on x86-64, rrarm/model/native.py)
 * the loop is vectorised through libmvec, in an AVX2 and a baseline clone chosen at load time;
 * math errno is off for it alone (the angles are finite: checked before).  Otherwise a plain loop. */
#if defined(RRARM_USE_MVEC) && defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
double sin(double) __attribute__((simd("notinbranch")));
double cos(double) __attribute__((simd("notinbranch")));
__attribute__((optimize("no-math-errno"), target_clones("avx2", "default")))
#endif
static void sincos_block(const double* q, double* s, double* c, npy_intp n) {
  for (npy_intp k = 0; k < n; ++k) { s[k] = sin(q[k]); c[k] = cos(q[k]); }
}

#define SC_BLOCK 64          /* states per sin/cos block: buffers on the stack, in L1 */

static int check_finite(const double* x, npy_intp n) {
  for (npy_intp k = 0; k < n; ++k) if (!isfinite(x[k])) return 0;
  return 1;
}

static PyObject* call_spec(const spec_t* s, PyObject* const* args, Py_ssize_t nargs, int batch) {
  if (nargs != s->n_in) {
    PyErr_Format(PyExc_TypeError, "%s() takes %d arguments, got %zd", s->name, s->n_in, nargs);
    return NULL;
  }
  PyArrayObject* arr[MAX_ARGS] = {0};
  const double* ptr[MAX_ARGS];
  npy_intp n_states = -1;
  PyObject* out = NULL;
  for (int i = 0; i < s->n_in; ++i) {
    arr[i] = (PyArrayObject*)PyArray_FROMANY(args[i], NPY_DOUBLE, 0, 0, NPY_ARRAY_IN_ARRAY);
    if (!arr[i]) {
      PyErr_Clear();
      PyErr_Format(PyExc_ValueError, "%s: argument '%s' is not convertible to a float array", s->name, s->in_names[i]);
      goto fail;
    }
    int nd = PyArray_NDIM(arr[i]);
    npy_intp* dims = PyArray_DIMS(arr[i]);
    if (batch && !s->in_shared[i]) {
      if (nd != 2 || dims[1] != s->in_nnz[i]) {
        PyErr_Format(PyExc_ValueError, "%s: argument '%s' must have shape (N, %d) for a batch, got ndim %d",
                     s->name, s->in_names[i], s->in_nnz[i], nd);
        goto fail;
      }
      if (n_states >= 0 && dims[0] != n_states) {
        PyErr_Format(PyExc_ValueError, "%s: argument '%s' has %zd states, the others %zd",
                     s->name, s->in_names[i], (Py_ssize_t)dims[0], (Py_ssize_t)n_states);
        goto fail;
      }
      n_states = dims[0];
    } else if (nd != 1 || dims[0] != s->in_nnz[i]) {
      PyErr_Format(PyExc_ValueError, "%s: argument '%s' must have shape (%d,), got ndim %d size %zd",
                   s->name, s->in_names[i], s->in_nnz[i], nd, (Py_ssize_t)PyArray_SIZE(arr[i]));
      goto fail;
    }
    ptr[i] = (const double*)PyArray_DATA(arr[i]);
    if (!check_finite(ptr[i], PyArray_SIZE(arr[i]))) {
      PyErr_Format(PyExc_ValueError, "%s: argument '%s' contains NaN or Inf", s->name, s->in_names[i]);
      goto fail;
    }
  }
  if (!batch) n_states = 1;
  if (n_states < 0) n_states = 1;   /* every argument shared */
  {
    npy_intp dims[3];
    int nd = 0;
    if (batch) dims[nd++] = n_states;
    dims[nd++] = s->out_rows;
    if (s->out_cols != 1) dims[nd++] = s->out_cols;
    out = PyArray_SimpleNew(nd, dims, NPY_DOUBLE);
    if (!out) goto fail;
  }
  {
    const int nnz_out = s->out_rows * s->out_cols;
    double* dst = (double*)PyArray_DATA((PyArrayObject*)out);
    casadi_real w[RRARM_MAX_W + 1], tmp[RRARM_MAX_OUT + 1];
    casadi_int iw[RRARM_MAX_IW + 1];
    const casadi_real* a[MAX_ARGS];
    casadi_real* r[1] = {tmp};
    /* Batches with a trig-free twin: sin/cos of a block of states first, then the twin per state
     * (q is the first argument of every such function: fn(q, ...) -> sc(q, s, c, ...)). */
    const int use_sc = batch && s->sc != NULL && s->n_in + 2 <= MAX_ARGS && s->in_nnz[0] == RRARM_NQ;
    double S[SC_BLOCK * RRARM_NQ], Cq[SC_BLOCK * RRARM_NQ];
    for (npy_intp j = 0; j < n_states; ++j) {
      int err;
      if (use_sc) {
        npy_intp b = j % SC_BLOCK;
        if (b == 0) {
          npy_intp nb = n_states - j < SC_BLOCK ? n_states - j : SC_BLOCK;
          sincos_block(ptr[0] + j * RRARM_NQ, S, Cq, nb * RRARM_NQ);
        }
        a[0] = ptr[0] + j * RRARM_NQ;
        a[1] = S + b * RRARM_NQ;
        a[2] = Cq + b * RRARM_NQ;
        for (int i = 1; i < s->n_in; ++i)
          a[i + 2] = ptr[i] + (!s->in_shared[i] ? j * s->in_nnz[i] : 0);
        err = s->sc(a, r, iw, w, 0);
      } else {
        for (int i = 0; i < s->n_in; ++i)
          a[i] = ptr[i] + ((batch && !s->in_shared[i]) ? j * s->in_nnz[i] : 0);
        err = s->fn(a, r, iw, w, 0);
      }
      if (err) {
        PyErr_Format(PyExc_RuntimeError, "%s: evaluation failed", s->name);
        goto fail;
      }
      /* CasADi stores column-major; numpy is row-major. */
      double* o = dst + j * nnz_out;
      for (int row = 0; row < s->out_rows; ++row)
        for (int col = 0; col < s->out_cols; ++col)
          o[row * s->out_cols + col] = tmp[col * s->out_rows + row];
    }
  }
  for (int i = 0; i < s->n_in; ++i) Py_XDECREF(arr[i]);
  return out;
fail:
  for (int i = 0; i < s->n_in; ++i) Py_XDECREF(arr[i]);
  Py_XDECREF(out);
  return NULL;
}

RRARM_METHOD_WRAPPERS

static PyMethodDef methods[] = {
  RRARM_METHOD_TABLE
  {NULL, NULL, 0, NULL}
};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, RRARM_MODULE_NAME, NULL, -1, methods};

PyMODINIT_FUNC RRARM_MODULE_INIT(void) {
  import_array();
  PyObject* m = PyModule_Create(&module);
  if (m) PyModule_AddStringConstant(m, "input_hash", RRARM_INPUT_HASH);
  return m;
}
