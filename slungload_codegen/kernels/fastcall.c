/* The one-state fast path of the C backend's checked kernel calls, as a CPython extension.
 *
 * ctypes costs about a microsecond a call before any work; this module makes the same call from C.
 * slungload_codegen/kernels/fastcall.py compiles it at first use (against Python's and NumPy's
 * headers) and registers each kernel's slungload_<name>_checked function pointer, taken from the
 * ctypes-loaded library.  fastcall.call(kernel, args) takes the happy path only: every argument an
 * exact float64 1-D C-contiguous array of its size (or, for P and gains, a Params or Gains object),
 * P and gains already known valid (their bytes are keys of the Python validator's own dicts), and
 * the C check passing (inputs finite, Z~, outputs finite).  Anything else returns None, and the
 * Python wrapper takes its full path, which checks again and words the error: so this module
 * decides nothing that the Python path does not.  Hand-written; not part of generated/. */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#define NPY_NO_DEPRECATED_API NPY_1_7_API_VERSION
#include <numpy/arrayobject.h>

#include <string.h>

#define FASTCALL_MAX 8 /* inputs + outputs of a kernel */

enum { PLAIN = 0, PARAMS = 1, GAINS = 2, SCALAR = 3 }; /* SCALAR: a Python float (or a 1-entry array) */

typedef struct {
    void *fn;
    int n_in, n_out;
    Py_ssize_t size[FASTCALL_MAX]; /* entries of each input */
    int kind[FASTCALL_MAX];        /* PLAIN, PARAMS or GAINS */
    int ndim[FASTCALL_MAX];        /* each output's shape */
    npy_intp shape[FASTCALL_MAX][2];
    PyObject *valid[3];            /* the validator's dicts of known-valid bytes (PARAMS, GAINS) */
    PyObject *types[3];            /* the Params and Gains classes */
    PyObject *array_name;          /* "_array" */
} kernel_t;

typedef int (*f1)(double *);
typedef int (*f2)(double *, double *);
typedef int (*f3)(double *, double *, double *);
typedef int (*f4)(double *, double *, double *, double *);
typedef int (*f5)(double *, double *, double *, double *, double *);
typedef int (*f6)(double *, double *, double *, double *, double *, double *);
typedef int (*f7)(double *, double *, double *, double *, double *, double *, double *);
typedef int (*f8)(double *, double *, double *, double *, double *, double *, double *, double *);

static void kernel_release(kernel_t *k)
{
    int j;
    for (j = 0; j < 3; ++j) {
        Py_XDECREF(k->valid[j]);
        Py_XDECREF(k->types[j]);
    }
    Py_XDECREF(k->array_name);
    PyMem_Free(k);
}

static void kernel_free(PyObject *capsule)
{
    kernel_t *k = (kernel_t *)PyCapsule_GetPointer(capsule, "slungload.kernel");
    if (k) kernel_release(k);
}

/* register(fn, sizes, kinds, shapes, valid_P, valid_gains, Params, Gains) -> capsule */
static PyObject *fastcall_register(PyObject *self, PyObject *args)
{
    unsigned long long fn;
    PyObject *sizes, *kinds, *shapes, *vP, *vG, *tP, *tG, *capsule;
    kernel_t *k;
    Py_ssize_t i;
    (void)self;
    if (!PyArg_ParseTuple(args, "KO!O!O!O!O!OO", &fn, &PyTuple_Type, &sizes, &PyTuple_Type, &kinds, &PyTuple_Type,
                          &shapes, &PyDict_Type, &vP, &PyDict_Type, &vG, &tP, &tG))
        return NULL;
    if (PyTuple_GET_SIZE(sizes) != PyTuple_GET_SIZE(kinds) ||
        PyTuple_GET_SIZE(sizes) + PyTuple_GET_SIZE(shapes) > FASTCALL_MAX || PyTuple_GET_SIZE(sizes) < 1) {
        PyErr_SetString(PyExc_ValueError, "fastcall.register: the kernel's arity is not supported");
        return NULL;
    }
    k = (kernel_t *)PyMem_Calloc(1, sizeof(kernel_t));
    if (!k) return PyErr_NoMemory();
    k->fn = (void *)(uintptr_t)fn;
    k->n_in = (int)PyTuple_GET_SIZE(sizes);
    k->n_out = (int)PyTuple_GET_SIZE(shapes);
    for (i = 0; i < k->n_in; ++i) {
        k->size[i] = PyLong_AsSsize_t(PyTuple_GET_ITEM(sizes, i));
        k->kind[i] = (int)PyLong_AsLong(PyTuple_GET_ITEM(kinds, i));
    }
    for (i = 0; i < k->n_out; ++i) {
        PyObject *shape = PyTuple_GET_ITEM(shapes, i);
        Py_ssize_t d, nd = PyTuple_Check(shape) ? PyTuple_GET_SIZE(shape) : -1;
        if (nd < 0 || nd > 2) {
            PyMem_Free(k);
            PyErr_SetString(PyExc_ValueError, "fastcall.register: an output must have 0, 1 or 2 dimensions");
            return NULL;
        }
        k->ndim[i] = (int)nd;
        for (d = 0; d < nd; ++d) k->shape[i][d] = (npy_intp)PyLong_AsSsize_t(PyTuple_GET_ITEM(shape, d));
    }
    if (PyErr_Occurred()) {
        PyMem_Free(k);
        return NULL;
    }
    k->valid[PARAMS] = vP;
    k->valid[GAINS] = vG;
    k->types[PARAMS] = tP;
    k->types[GAINS] = tG;
    Py_INCREF(vP);
    Py_INCREF(vG);
    Py_INCREF(tP);
    Py_INCREF(tG);
    k->array_name = PyUnicode_InternFromString("_array");
    capsule = PyCapsule_New(k, "slungload.kernel", kernel_free);
    if (!capsule) kernel_release(k); /* no capsule owns it */
    return capsule;
}

/* the data of an exact float64 1-D C-contiguous array of `size` entries, else NULL */
static double *exact(PyObject *a, Py_ssize_t size)
{
    PyArrayObject *arr;
    if (!PyArray_CheckExact(a)) return NULL;
    arr = (PyArrayObject *)a;
    if (PyArray_TYPE(arr) != NPY_DOUBLE || PyArray_NDIM(arr) != 1 || PyArray_DIM(arr, 0) != size ||
        !PyArray_IS_C_CONTIGUOUS(arr) || !PyArray_ISALIGNED(arr))
        return NULL;
    return (double *)PyArray_DATA(arr);
}

/* P or gains: a Params/Gains object (valid when built), or an array whose bytes are known valid */
static double *valid_parameters(const kernel_t *k, int kind, PyObject *a, Py_ssize_t size)
{
    double *data;
    PyObject *key;
    int known;
    if ((PyObject *)Py_TYPE(a) == k->types[kind]) {
        PyObject *arr = PyObject_GetAttr(a, k->array_name);
        if (!arr) {
            PyErr_Clear();
            return NULL;
        }
        data = exact(arr, size);
        Py_DECREF(arr); /* the object keeps its array alive */
        return data;
    }
    data = exact(a, size);
    if (!data) return NULL;
    key = PyBytes_FromStringAndSize((const char *)data, size * (Py_ssize_t)sizeof(double));
    if (!key) {
        PyErr_Clear();
        return NULL;
    }
    known = PyDict_Contains(k->valid[kind], key);
    Py_DECREF(key);
    if (known != 1) {
        PyErr_Clear();
        return NULL;
    }
    return data;
}

/* call(kernel, args) -> the output (one) or a tuple of them; None to take the full path.  A
 * function without outputs (a check) gives True or False, whether its status is SLUNGLOAD_OK. */
static PyObject *fastcall_call(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    kernel_t *k;
    PyObject *tuple, *outs[FASTCALL_MAX];
    double *p[FASTCALL_MAX], scalars[FASTCALL_MAX];
    int i, status;
    (void)self;
    if (nargs != 2 || !PyTuple_CheckExact(args[1])) Py_RETURN_NONE;
    k = (kernel_t *)PyCapsule_GetPointer(args[0], "slungload.kernel");
    if (!k) return NULL;
    tuple = args[1];
    if (PyTuple_GET_SIZE(tuple) != k->n_in) Py_RETURN_NONE;
    for (i = 0; i < k->n_in; ++i) {
        PyObject *a = PyTuple_GET_ITEM(tuple, i);
        if (k->kind[i] == SCALAR && PyFloat_CheckExact(a)) {
            scalars[i] = PyFloat_AS_DOUBLE(a);
            p[i] = &scalars[i];
            continue;
        }
        p[i] = k->kind[i] == PLAIN || k->kind[i] == SCALAR ? exact(a, k->size[i])
                                                         : valid_parameters(k, k->kind[i], a, k->size[i]);
        if (!p[i]) Py_RETURN_NONE;
    }
    for (i = 0; i < k->n_out; ++i) {
        outs[i] = PyArray_SimpleNew(k->ndim[i], k->shape[i], NPY_DOUBLE);
        if (!outs[i]) {
            while (i--) Py_DECREF(outs[i]);
            return NULL;
        }
        p[k->n_in + i] = (double *)PyArray_DATA((PyArrayObject *)outs[i]);
    }
    switch (k->n_in + k->n_out) {
    case 1: status = ((f1)k->fn)(p[0]); break;
    case 2: status = ((f2)k->fn)(p[0], p[1]); break;
    case 3: status = ((f3)k->fn)(p[0], p[1], p[2]); break;
    case 4: status = ((f4)k->fn)(p[0], p[1], p[2], p[3]); break;
    case 5: status = ((f5)k->fn)(p[0], p[1], p[2], p[3], p[4]); break;
    case 6: status = ((f6)k->fn)(p[0], p[1], p[2], p[3], p[4], p[5]); break;
    case 7: status = ((f7)k->fn)(p[0], p[1], p[2], p[3], p[4], p[5], p[6]); break;
    case 8: status = ((f8)k->fn)(p[0], p[1], p[2], p[3], p[4], p[5], p[6], p[7]); break;
    default: status = -1;
    }
    if (k->n_out == 0) return PyBool_FromLong(status == 0);
    if (status != 0) { /* the full path finds the failure again and words it */
        for (i = 0; i < k->n_out; ++i) Py_DECREF(outs[i]);
        Py_RETURN_NONE;
    }
    if (k->n_out == 1) return outs[0];
    tuple = PyTuple_New(k->n_out);
    if (!tuple) {
        for (i = 0; i < k->n_out; ++i) Py_DECREF(outs[i]);
        return NULL;
    }
    for (i = 0; i < k->n_out; ++i) PyTuple_SET_ITEM(tuple, i, outs[i]);
    return tuple;
}

static PyMethodDef methods[] = {
    {"register", fastcall_register, METH_VARARGS, "register(fn, sizes, kinds, shapes, valid_P, valid_gains, Params, Gains)"},
    {"call", (PyCFunction)(void (*)(void))fastcall_call, METH_FASTCALL, "call(kernel, args): outputs, or None"},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "slungload_fastcall", NULL, -1, methods,
                                    NULL, NULL, NULL, NULL};

PyMODINIT_FUNC PyInit_slungload_fastcall(void)
{
    import_array();
    return PyModule_Create(&module);
}
