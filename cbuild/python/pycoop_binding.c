/* pycoop._binding — one generated kernel called from Python without ctypes.
 *
 * A Kernel object is made once per pycoop._library.Kernel from the address of a model table
 * (pycoop_model.h) and a slot; it owns CasADi's work arrays and a column-major scratch for every
 * output, and calls the kernel through the table's function pointer, so one extension serves the
 * built-in model and every model compiled at user time. Inputs are used in place when they are
 * exactly what the kernel takes (aligned float64 ndarrays, every value finite: vectors C-contiguous
 * as (n,), (n, 1) or (1, n), matrices column-major); anything else is refused by returning the index of
 * the input, so that Python converts it or raises its own message (pycoop.checks.as_array). Outputs
 * are new C-ordered arrays, vectors 1-D, exactly as the ctypes path returns them.
 *
 * The C runtime and the model libraries do not depend on this module.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#define NPY_NO_DEPRECATED_API NPY_1_7_API_VERSION
#include <numpy/arrayobject.h>

#include <math.h>
#include <string.h>

#include "pycoop_model.h"

#define MAX_ARGS 64

typedef struct {
    PyObject_HEAD
    const pycoop_kernel *kernel;
    int n_in, n_out, health;       /* health: index of the health output, -1 if none */
    double tolerance;              /* healthy where every health entry is >= this */
    npy_intp in_rows[MAX_ARGS], in_cols[MAX_ARGS];
    npy_intp out_rows[MAX_ARGS], out_cols[MAX_ARGS];
    PyObject *names;               /* tuple of output names (str) */
    int *iw;
    double *w, *scratch;           /* CasADi's work; every output, column-major, back to back */
    npy_intp scratch_offset[MAX_ARGS];
} KernelObject;

static void kernel_dealloc(KernelObject *self)
{
    Py_XDECREF(self->names);
    PyMem_Free(self->iw);
    PyMem_Free(self->w);
    PyMem_Free(self->scratch);
    Py_TYPE(self)->tp_free((PyObject *)self);
}

static int shape_pair(PyObject *item, npy_intp *rows, npy_intp *cols)
{
    long r, c;
    if (!PyArg_ParseTuple(item, "ll", &r, &c)) return -1;
    if (r < 1 || c < 1) {
        PyErr_Format(PyExc_ValueError, "shape (%ld, %ld): expected positive sizes", r, c);
        return -1;
    }
    *rows = r;
    *cols = c;
    return 0;
}

/* Kernel(table_address, slot, input_shapes, output_shapes, output_names, health, tolerance) */
static int kernel_init(KernelObject *self, PyObject *args, PyObject *kwds)
{
    unsigned long long address;
    int slot, health, i;
    double tolerance;
    PyObject *ins, *outs, *names;
    npy_intp total = 0;
    const pycoop_model *m;
    (void)kwds;
    if (!PyArg_ParseTuple(args, "KiO!O!O!id", &address, &slot, &PyTuple_Type, &ins, &PyTuple_Type, &outs,
                          &PyTuple_Type, &names, &health, &tolerance))
        return -1;
    m = (const pycoop_model *)(size_t)address;
    if (!m) {
        PyErr_SetString(PyExc_ValueError, "model table: expected the address of a model table, got 0 (NULL)");
        return -1;
    }
    if (m->abi_version != PYCOOP_MODEL_ABI_VERSION || slot < 0 || slot >= PYCOOP_N_KERNELS ||
        !m->kernels[slot].eval) {
        PyErr_Format(PyExc_ValueError, "model table %p, slot %d: expected a table of model ABI %d with a "
                     "kernel in that slot", (const void *)m, slot, PYCOOP_MODEL_ABI_VERSION);
        return -1;
    }
    self->kernel = &m->kernels[slot];
    self->n_in = (int)PyTuple_GET_SIZE(ins);
    self->n_out = (int)PyTuple_GET_SIZE(outs);
    if (self->n_in != self->kernel->n_in || self->n_out != self->kernel->n_out ||
        PyTuple_GET_SIZE(names) != self->n_out || self->kernel->sz_arg > MAX_ARGS ||
        self->kernel->sz_res > MAX_ARGS || health < -1 || health >= self->n_out) {
        PyErr_Format(PyExc_ValueError, "kernel %s: %d inputs and %d outputs in the table, %d and %d given",
                     self->kernel->name, self->kernel->n_in, self->kernel->n_out, self->n_in, self->n_out);
        return -1;
    }
    for (i = 0; i < self->n_in; ++i) {
        if (shape_pair(PyTuple_GET_ITEM(ins, i), &self->in_rows[i], &self->in_cols[i])) return -1;
    }
    for (i = 0; i < self->n_out; ++i) {
        if (shape_pair(PyTuple_GET_ITEM(outs, i), &self->out_rows[i], &self->out_cols[i])) return -1;
        self->scratch_offset[i] = total;
        total += self->out_rows[i] * self->out_cols[i];
    }
    self->health = health;
    self->tolerance = tolerance;
    Py_XSETREF(self->names, Py_NewRef(names));
    PyMem_Free(self->iw);
    PyMem_Free(self->w);
    PyMem_Free(self->scratch);
    self->iw = PyMem_Malloc(sizeof(int) * (size_t)(self->kernel->sz_iw > 0 ? self->kernel->sz_iw : 1));
    self->w = PyMem_Malloc(sizeof(double) * (size_t)(self->kernel->sz_w > 0 ? self->kernel->sz_w : 1));
    self->scratch = PyMem_Malloc(sizeof(double) * (size_t)total);
    if (!self->iw || !self->w || !self->scratch) {
        PyErr_NoMemory();
        return -1;
    }
    return 0;
}

/* The data of an input of rows x cols if it can be used in place, else NULL: a vector as (n,),
 * (n, 1) or (1, n), C-contiguous; a matrix as (rows, cols), Fortran-contiguous (column-major). */
static const double *usable(PyObject *obj, npy_intp rows, npy_intp cols)
{
    PyArrayObject *a;
    npy_intp n;
    const npy_intp size = rows * cols;
    const double *x;
    int nd;
    if (!PyArray_CheckExact(obj)) return NULL;
    a = (PyArrayObject *)obj;
    nd = PyArray_NDIM(a);
    if (PyArray_TYPE(a) != NPY_DOUBLE || !PyArray_ISALIGNED(a) || PyArray_ISBYTESWAPPED(a) ||
        PyArray_SIZE(a) != size)
        return NULL;
    if (cols == 1) {
        if (!PyArray_IS_C_CONTIGUOUS(a) || (nd == 2 ? (PyArray_DIM(a, 0) != 1 && PyArray_DIM(a, 1) != 1) : nd != 1))
            return NULL;
    } else if (nd != 2 || PyArray_DIM(a, 0) != rows || !PyArray_IS_F_CONTIGUOUS(a)) {
        return NULL;
    }
    x = (const double *)PyArray_DATA(a);
    for (n = 0; n < size; ++n)
        if (!isfinite(x[n])) return NULL;
    return x;
}

static int all_finite(const double *x, npy_intp n)
{
    npy_intp i;
    for (i = 0; i < n; ++i)
        if (!isfinite(x[i])) return 0;
    return 1;
}

/* Evaluate; -1 with an exception set, else the index of a refused input (>= 0) or KERNEL_DONE. */
#define KERNEL_DONE (-2)
static int evaluate(KernelObject *self, PyObject *inputs)
{
    const double *arg[MAX_ARGS];
    double *res[MAX_ARGS];
    int i;
    if (!PyTuple_Check(inputs) || PyTuple_GET_SIZE(inputs) != self->n_in) {
        PyErr_Format(PyExc_TypeError, "kernel %s: expected a tuple of %d inputs", self->kernel->name, self->n_in);
        return -1;
    }
    for (i = 0; i < self->n_in; ++i)
        if (!(arg[i] = usable(PyTuple_GET_ITEM(inputs, i), self->in_rows[i], self->in_cols[i]))) return i;
    for (i = self->n_in; i < self->kernel->sz_arg; ++i) arg[i] = 0;
    for (i = 0; i < self->n_out; ++i) res[i] = self->scratch + self->scratch_offset[i];
    for (i = self->n_out; i < self->kernel->sz_res; ++i) res[i] = 0;
    if (self->kernel->eval(arg, res, self->iw, self->w, 0)) {
        PyErr_Format(PyExc_RuntimeError, "%s returned a non-zero status", self->kernel->name);
        return -1;
    }
    return KERNEL_DONE;
}

/* A new C-ordered array of output i from the column-major scratch (vectors 1-D). */
static PyObject *output(KernelObject *self, int i)
{
    const npy_intp rows = self->out_rows[i], cols = self->out_cols[i];
    const double *src = self->scratch + self->scratch_offset[i];
    npy_intp dims[2] = {rows, cols}, r, c;
    PyObject *arr = PyArray_SimpleNew(cols == 1 ? 1 : 2, dims, NPY_DOUBLE);
    double *dst;
    if (!arr) return NULL;
    dst = (double *)PyArray_DATA((PyArrayObject *)arr);
    if (cols == 1) {
        memcpy(dst, src, sizeof(double) * (size_t)rows);
    } else {
        for (r = 0; r < rows; ++r)
            for (c = 0; c < cols; ++c) dst[r * cols + c] = src[c * rows + r];
    }
    return arr;
}

/* The outputs as a dict of new arrays, the health output left out where skip_health. */
static PyObject *outputs(KernelObject *self, int skip_health)
{
    PyObject *out = PyDict_New();
    int i;
    if (!out) return NULL;
    for (i = 0; i < self->n_out; ++i) {
        if (skip_health && i == self->health) continue;
        PyObject *arr = output(self, i);
        if (!arr || PyDict_SetItem(out, PyTuple_GET_ITEM(self->names, i), arr)) {
            Py_XDECREF(arr);
            Py_DECREF(out);
            return NULL;
        }
        Py_DECREF(arr);
    }
    return out;
}

/* 0: healthy and every other output finite; 1: a health entry below the tolerance (or NaN);
 * 2: healthy, but another output is not finite. */
static long verdict(KernelObject *self)
{
    int i;
    if (self->health >= 0) {
        const double *h = self->scratch + self->scratch_offset[self->health];
        const npy_intp n = self->out_rows[self->health] * self->out_cols[self->health];
        npy_intp j;
        for (j = 0; j < n; ++j)
            if (!(h[j] >= self->tolerance) || !isfinite(h[j])) return 1;
    }
    for (i = 0; i < self->n_out; ++i)
        if (i != self->health &&
            !all_finite(self->scratch + self->scratch_offset[i], self->out_rows[i] * self->out_cols[i]))
            return 2;
    return 0;
}

/* call(inputs) -> dict of outputs, or the index (int) of an input that cannot be used as is. */
static PyObject *kernel_call_method(KernelObject *self, PyObject *inputs)
{
    const int status = evaluate(self, inputs);
    if (status == -1) return NULL;
    if (status != KERNEL_DONE) return PyLong_FromLong(status);
    return outputs(self, 0);
}

/* checked(inputs, outputs=True) -> (verdict, dict) with verdict 0 (healthy, finite), 1
 * (unhealthy) or 2 (an output not finite), or (3, index) for an input that cannot be used as is.
 * On verdict 0 the dict leaves the health output out, and is None where outputs is false. */
static PyObject *kernel_checked_method(KernelObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    int status, judged, wanted = 1;
    PyObject *out;
    if (nargs < 1 || nargs > 2) {
        PyErr_SetString(PyExc_TypeError, "checked(inputs, outputs=True): one or two arguments");
        return NULL;
    }
    if (nargs == 2 && (wanted = PyObject_IsTrue(args[1])) < 0) return NULL;
    status = evaluate(self, args[0]);
    if (status == -1) return NULL;
    if (status != KERNEL_DONE) return Py_BuildValue("(li)", 3L, status);
    judged = (int)verdict(self);
    if (judged == 0 && !wanted) return Py_BuildValue("(iO)", 0, Py_None);
    if (!(out = outputs(self, judged == 0))) return NULL;
    return Py_BuildValue("(iN)", judged, out);
}

static PyMethodDef kernel_methods[] = {
    {"call", (PyCFunction)kernel_call_method, METH_O,
     "call(inputs) -> dict of outputs, or the index of the first input not usable as is."},
    {"checked", (PyCFunction)(void (*)(void))kernel_checked_method, METH_FASTCALL,
     "checked(inputs, outputs=True) -> (verdict, dict): 0 healthy and finite (the dict without the health "
     "output; None where outputs is false), 1 unhealthy, 2 an output not finite; (3, index) for an input "
     "not usable as is."},
    {NULL, NULL, 0, NULL}};

static PyTypeObject KernelType = {
    PyVarObject_HEAD_INIT(NULL, 0)
    .tp_name = "pycoop._binding.Kernel",
    .tp_basicsize = sizeof(KernelObject),
    .tp_dealloc = (destructor)kernel_dealloc,
    .tp_flags = Py_TPFLAGS_DEFAULT,
    .tp_doc = "Kernel(table_address, slot, input_shapes, output_shapes, output_names, health, tolerance): "
              "one generated kernel of a model table, called in place.",
    .tp_methods = kernel_methods,
    .tp_init = (initproc)kernel_init,
    .tp_new = PyType_GenericNew,
};

/* ---- the runtime's closure solve, called through its address (the binding links no library) ---- */
typedef int (*closure_solve_fn)(const pycoop_model *m, const double *kin, const double *q, double *qc,
                                double *residual, int *iterations);

/* A float64 C-contiguous aligned array of `size` values (writable if asked), else NULL with
 * ValueError naming it. */
static double *vector(PyObject *obj, const char *name, npy_intp size, int writable)
{
    PyArrayObject *a = (PyArrayObject *)obj;
    if (!PyArray_Check(obj) || PyArray_TYPE(a) != NPY_DOUBLE || !PyArray_IS_C_CONTIGUOUS(a) ||
        !PyArray_ISALIGNED(a) || PyArray_ISBYTESWAPPED(a) || PyArray_SIZE(a) != size ||
        (writable && !PyArray_ISWRITEABLE(a))) {
        PyErr_Format(PyExc_ValueError, "closure_solve: %s: expected a%s C-contiguous float64 array of %zd values",
                     name, writable ? " writable" : "", (Py_ssize_t)size);
        return NULL;
    }
    return (double *)PyArray_DATA(a);
}

/* closure_solve(function, table, kin, q, qc, residual) -> (status, iterations): the runtime's
 * pycoop_closure_solve at the address `function`, on arrays the caller has checked (q finite). */
static PyObject *closure_solve(PyObject *module, PyObject *const *args, Py_ssize_t nargs)
{
    unsigned long long fn, address;
    const pycoop_model *m;
    const double *kin, *q;
    double *qc, *residual;
    int iterations = 0, status;
    (void)module;
    if (nargs != 6) {
        PyErr_SetString(PyExc_TypeError, "closure_solve(function, table, kin, q, qc, residual): six arguments");
        return NULL;
    }
    fn = PyLong_AsUnsignedLongLong(args[0]);
    address = PyLong_AsUnsignedLongLong(args[1]);
    if (PyErr_Occurred()) return NULL;
    m = (const pycoop_model *)(size_t)address;
    if (!fn || !m || m->abi_version != PYCOOP_MODEL_ABI_VERSION) {
        PyErr_SetString(PyExc_ValueError, "closure_solve: expected the runtime's function and a model table");
        return NULL;
    }
    if (!(kin = vector(args[2], "kin", m->n_kin, 0)) || !(q = vector(args[3], "q", m->n_coordinates, 0)) ||
        !(qc = vector(args[4], "qc", m->n_carried, 1)) || !(residual = vector(args[5], "residual", m->n_carried, 1)))
        return NULL;
    status = ((closure_solve_fn)(size_t)fn)(m, kin, q, qc, residual, &iterations);
    return Py_BuildValue("(ii)", status, iterations);
}

static PyMethodDef module_methods[] = {
    {"closure_solve", (PyCFunction)(void (*)(void))closure_solve, METH_FASTCALL,
     "closure_solve(function, table, kin, q, qc, residual) -> (status, iterations): the runtime's "
     "pycoop_closure_solve (at address `function`) on float64 arrays; qc is the warm start, then the solution."},
    {NULL, NULL, 0, NULL}};

static struct PyModuleDef binding_module = {
    PyModuleDef_HEAD_INIT, "_binding",
    "pycoop's CPython binding of generated kernels (through a model table's function pointers).", -1,
    module_methods, NULL, NULL, NULL, NULL};

PyMODINIT_FUNC PyInit__binding(void)
{
    PyObject *module;
    import_array();
    if (PyType_Ready(&KernelType) < 0) return NULL;
    if (!(module = PyModule_Create(&binding_module))) return NULL;
    if (PyModule_AddObjectRef(module, "Kernel", (PyObject *)&KernelType) < 0 ||
        PyModule_AddIntConstant(module, "MODEL_ABI_VERSION", PYCOOP_MODEL_ABI_VERSION) < 0) {
        Py_DECREF(module);
        return NULL;
    }
    return module;
}
