// Per-vehicle libsumo calls for a whole fleet in one Python call (compiled.py builds and
// loads this module; plugin/sense.py, plugin/controller.py and controller.py use it).
//
// It links against the `_libsumo.so` that Python's libsumo has loaded, so it calls the very
// simulation that Python drives. Each Python call of a libsumo getter costs a frame, an
// argument tuple and a float object per vehicle; here a vehicle costs SUMO's own lookup.

#define PY_SSIZE_T_CLEAN
#include <Python.h>

#include <string>

#include <libsumo/Vehicle.h>

namespace {

PyObject* traci_error = nullptr;  // the exception class raised for SUMO's errors

struct Doubles {  // a writable float64 buffer of a given length (a numpy array)
    Py_buffer view{};
    double* data = nullptr;

    bool get(PyObject* obj, Py_ssize_t n) {
        if (PyObject_GetBuffer(obj, &view, PyBUF_WRITABLE | PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) < 0) {
            return false;
        }
        if (view.itemsize != 8 || view.len != n * 8 || view.format == nullptr ||
            std::string(view.format) != "d") {
            PyBuffer_Release(&view);
            PyErr_SetString(PyExc_TypeError, "expected a contiguous float64 array, one entry a vehicle");
            return false;
        }
        data = static_cast<double*>(view.buf);
        return true;
    }
    ~Doubles() {
        if (data != nullptr) PyBuffer_Release(&view);
    }
};

struct PythonError {};  // a Python exception is set already

void assign(PyObject* str, std::string& out) {
    Py_ssize_t n;
    const char* p = PyUnicode_AsUTF8AndSize(str, &n);
    if (p == nullptr) throw PythonError();
    out.assign(p, static_cast<size_t>(n));
}

// Runs `body`, turning SUMO's C++ exceptions into Python ones; false if one is set.
template <typename F>
bool guarded(F body) {
    try {
        body();
    } catch (const PythonError&) {
    } catch (const std::exception& e) {
        PyErr_SetString(traci_error, e.what());
    } catch (...) {
        PyErr_SetString(traci_error, "unknown error in SUMO");
    }
    return !PyErr_Occurred();
}

// read(ids, before, v, pos) -> lanes
// Speeds into `v` (unless None) and lane positions into `pos`; returns the lane ids, where a
// vehicle's lane equals its entry of `before` (a list as long as `ids`, or empty) as that very
// object, so that comparing with `before` is an identity test for most vehicles.
PyObject* read(PyObject*, PyObject* args) {
    PyObject *ids, *before, *v_obj, *pos_obj;
    if (!PyArg_ParseTuple(args, "O!O!OO", &PyList_Type, &ids, &PyList_Type, &before, &v_obj,
                          &pos_obj)) {
        return nullptr;
    }
    const Py_ssize_t n = PyList_GET_SIZE(ids);
    const bool compare = PyList_GET_SIZE(before) == n;
    Doubles v, pos;
    if ((v_obj != Py_None && !v.get(v_obj, n)) || !pos.get(pos_obj, n)) return nullptr;
    PyObject* lanes = PyList_New(n);
    if (lanes == nullptr) return nullptr;
    std::string id;
    const bool ok = guarded([&] {
        for (Py_ssize_t i = 0; i < n; ++i) {
            assign(PyList_GET_ITEM(ids, i), id);
            if (v.data != nullptr) v.data[i] = libsumo::Vehicle::getSpeed(id);
            pos.data[i] = libsumo::Vehicle::getLanePosition(id);
            const std::string lane = libsumo::Vehicle::getLaneID(id);
            PyObject* item = nullptr;
            if (compare) {
                PyObject* old = PyList_GET_ITEM(before, i);
                Py_ssize_t m;
                const char* p = PyUnicode_Check(old) ? PyUnicode_AsUTF8AndSize(old, &m) : nullptr;
                if (p == nullptr) PyErr_Clear();
                if (p != nullptr && static_cast<size_t>(m) == lane.size() &&
                    lane.compare(0, lane.size(), p, static_cast<size_t>(m)) == 0) {
                    Py_INCREF(old);
                    item = old;
                }
            }
            if (item == nullptr) {
                item = PyUnicode_FromStringAndSize(lane.data(), static_cast<Py_ssize_t>(lane.size()));
                if (item == nullptr) throw PythonError();
            }
            PyList_SET_ITEM(lanes, i, item);  // the list's unset items are NULL: safe to drop
        }
    });
    if (!ok) {
        Py_DECREF(lanes);
        return nullptr;
    }
    return lanes;
}

// set_speeds(ids, v_next, sent) -> count
// setSpeed(ids[i], v_next[i]) wherever v_next[i] != sent[i] (NaN in `sent`: every one);
// returns how many were sent.
PyObject* set_speeds(PyObject*, PyObject* args) {
    PyObject *ids, *v_obj, *sent_obj;
    if (!PyArg_ParseTuple(args, "O!OO", &PyList_Type, &ids, &v_obj, &sent_obj)) return nullptr;
    const Py_ssize_t n = PyList_GET_SIZE(ids);
    Doubles v, sent;
    if (!v.get(v_obj, n) || !sent.get(sent_obj, n)) return nullptr;
    long count = 0;
    std::string id;
    const bool ok = guarded([&] {
        for (Py_ssize_t i = 0; i < n; ++i) {
            if (v.data[i] == sent.data[i]) continue;
            assign(PyList_GET_ITEM(ids, i), id);
            libsumo::Vehicle::setSpeed(id, v.data[i]);
            ++count;
        }
    });
    return ok ? PyLong_FromLong(count) : nullptr;
}

// allowed_speeds(ids, out): getAllowedSpeed of each vehicle into `out`.
PyObject* allowed_speeds(PyObject*, PyObject* args) {
    PyObject *ids, *out_obj;
    if (!PyArg_ParseTuple(args, "O!O", &PyList_Type, &ids, &out_obj)) return nullptr;
    const Py_ssize_t n = PyList_GET_SIZE(ids);
    Doubles out;
    if (!out.get(out_obj, n)) return nullptr;
    std::string id;
    const bool ok = guarded([&] {
        for (Py_ssize_t i = 0; i < n; ++i) {
            assign(PyList_GET_ITEM(ids, i), id);
            out.data[i] = libsumo::Vehicle::getAllowedSpeed(id);
        }
    });
    if (!ok) return nullptr;
    Py_RETURN_NONE;
}

PyObject* set_error(PyObject*, PyObject* cls) {
    if (!PyType_Check(cls) || !PyType_IsSubtype(reinterpret_cast<PyTypeObject*>(cls),
                                                reinterpret_cast<PyTypeObject*>(PyExc_Exception))) {
        PyErr_SetString(PyExc_TypeError, "expected an exception class");
        return nullptr;
    }
    Py_INCREF(cls);
    Py_XSETREF(traci_error, cls);
    Py_RETURN_NONE;
}

PyMethodDef methods[] = {
    {"read", read, METH_VARARGS, "read(ids, before, v, pos) -> lanes"},
    {"set_speeds", set_speeds, METH_VARARGS, "set_speeds(ids, v_next, sent) -> count"},
    {"allowed_speeds", allowed_speeds, METH_VARARGS, "allowed_speeds(ids, out)"},
    {"set_error", set_error, METH_O, "set_error(cls): the class SUMO's errors are raised as"},
    {nullptr, nullptr, 0, nullptr},
};

PyModuleDef module = {PyModuleDef_HEAD_INIT, "_batch", "libsumo calls for a fleet", -1, methods};

}  // namespace

PyMODINIT_FUNC PyInit__batch(void) {
    Py_INCREF(PyExc_RuntimeError);
    traci_error = PyExc_RuntimeError;
    return PyModule_Create(&module);
}
