// Per-vehicle libsumo calls for a whole fleet in one Python call (compiled.py builds and
// loads this module; plugin/sense.py, plugin/ahead.py, plugin/controller.py and
// controller.py use it).
//
// It links against the `_libsumo.so` that Python's libsumo has loaded, so it calls the very
// simulation that Python drives. Each Python call of a libsumo getter costs a frame, an
// argument tuple and a float object per vehicle; here a vehicle costs SUMO's own lookup.

#define PY_SSIZE_T_CLEAN
#include <Python.h>

#include <string>

#include <vector>

#include <libsumo/Lane.h>
#include <libsumo/TrafficLight.h>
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

// `value` as a str: `old` itself where it is a str of the same text, else a new one.
PyObject* same_or_new(const std::string& value, PyObject* old) {
    if (old != nullptr && PyUnicode_Check(old)) {
        Py_ssize_t m;
        const char* p = PyUnicode_AsUTF8AndSize(old, &m);
        if (p == nullptr) throw PythonError();
        if (static_cast<size_t>(m) == value.size() && value.compare(0, value.size(), p, m) == 0) {
            Py_INCREF(old);
            return old;
        }
    }
    PyObject* item = PyUnicode_FromStringAndSize(value.data(), static_cast<Py_ssize_t>(value.size()));
    if (item == nullptr) throw PythonError();
    return item;
}

// read(ids, before, v, pos) -> (lanes, moved)
// Speeds into `v` and lane positions into `pos`. Returns the lane ids, where a
// vehicle's lane equals its entry of `before` (a list as long as `ids`, or empty) as that very
// object, and the indices whose lane differs from `before` (none if `before` is empty).
PyObject* read(PyObject*, PyObject* args) {
    PyObject *ids, *before, *v_obj, *pos_obj;
    if (!PyArg_ParseTuple(args, "O!O!OO", &PyList_Type, &ids, &PyList_Type, &before, &v_obj,
                          &pos_obj)) {
        return nullptr;
    }
    const Py_ssize_t n = PyList_GET_SIZE(ids);
    const bool compare = PyList_GET_SIZE(before) == n;
    Doubles v, pos;
    if (!v.get(v_obj, n) || !pos.get(pos_obj, n)) return nullptr;
    PyObject* lanes = PyList_New(n);
    if (lanes == nullptr) return nullptr;
    PyObject* moved = PyList_New(0);
    if (moved == nullptr) {
        Py_DECREF(lanes);
        return nullptr;
    }
    std::string id;
    const bool ok = guarded([&] {
        for (Py_ssize_t i = 0; i < n; ++i) {
            assign(PyList_GET_ITEM(ids, i), id);
            v.data[i] = libsumo::Vehicle::getSpeed(id);
            pos.data[i] = libsumo::Vehicle::getLanePosition(id);
            PyObject* old = compare ? PyList_GET_ITEM(before, i) : nullptr;
            PyObject* lane = same_or_new(libsumo::Vehicle::getLaneID(id), old);
            PyList_SET_ITEM(lanes, i, lane);  // the list's unset items are NULL: safe to drop
            if (compare && lane != old) {
                PyObject* k = PyLong_FromSsize_t(i);
                if (k == nullptr || PyList_Append(moved, k) < 0) {
                    Py_XDECREF(k);
                    throw PythonError();
                }
                Py_DECREF(k);
            }
        }
    });
    if (!ok) {
        Py_DECREF(lanes);
        Py_DECREF(moved);
        return nullptr;
    }
    PyObject* out = PyTuple_Pack(2, lanes, moved);
    Py_DECREF(lanes);
    Py_DECREF(moved);
    return out;
}

// others(slot) -> ids: the vehicles on the road, in getIDList's order, that are not keys of
// the dict `slot` (the controlled ones).
PyObject* others(PyObject*, PyObject* slot) {
    if (!PyDict_Check(slot)) {
        PyErr_SetString(PyExc_TypeError, "expected a dict of the controlled vehicles");
        return nullptr;
    }
    PyObject* out = PyList_New(0);
    if (out == nullptr) return nullptr;
    const bool ok = guarded([&] {
        for (const std::string& vid : libsumo::Vehicle::getIDList()) {
            PyObject* name = PyUnicode_FromStringAndSize(vid.data(), static_cast<Py_ssize_t>(vid.size()));
            if (name == nullptr) throw PythonError();
            const int mine = PyDict_Contains(slot, name);
            if (mine < 0 || (mine == 0 && PyList_Append(out, name) < 0)) {
                Py_DECREF(name);
                throw PythonError();
            }
            Py_DECREF(name);
        }
    });
    if (!ok) {
        Py_DECREF(out);
        return nullptr;
    }
    return out;
}

// route_ids(ids, before) -> routes: each vehicle's route id, `before`'s object where equal.
PyObject* route_ids(PyObject*, PyObject* args) {
    PyObject *ids, *before;
    if (!PyArg_ParseTuple(args, "O!O!", &PyList_Type, &ids, &PyList_Type, &before)) return nullptr;
    const Py_ssize_t n = PyList_GET_SIZE(ids);
    const bool compare = PyList_GET_SIZE(before) == n;
    PyObject* routes = PyList_New(n);
    if (routes == nullptr) return nullptr;
    std::string id;
    const bool ok = guarded([&] {
        for (Py_ssize_t i = 0; i < n; ++i) {
            assign(PyList_GET_ITEM(ids, i), id);
            PyObject* old = compare ? PyList_GET_ITEM(before, i) : nullptr;
            PyList_SET_ITEM(routes, i, same_or_new(libsumo::Vehicle::getRouteID(id), old));
        }
    });
    if (!ok) {
        Py_DECREF(routes);
        return nullptr;
    }
    return routes;
}

// light_states(tls, states, which) -> changed
// The red-yellow-green state of the lights tls[k] for each k in the list `which`. Where one
// differs from states[k] (`states` as long as `tls`), that entry is replaced; returns those k.
PyObject* light_states(PyObject*, PyObject* args) {
    PyObject *tls, *states, *which;
    if (!PyArg_ParseTuple(args, "O!O!O!", &PyList_Type, &tls, &PyList_Type, &states, &PyList_Type,
                          &which)) {
        return nullptr;
    }
    const Py_ssize_t n = PyList_GET_SIZE(tls);
    if (PyList_GET_SIZE(states) != n) {
        PyErr_SetString(PyExc_ValueError, "expected one state for each light");
        return nullptr;
    }
    PyObject* changed = PyList_New(0);
    if (changed == nullptr) return nullptr;
    std::string id;
    const bool ok = guarded([&] {
        for (Py_ssize_t j = 0; j < PyList_GET_SIZE(which); ++j) {
            PyObject* kobj = PyList_GET_ITEM(which, j);
            const Py_ssize_t k = PyLong_AsSsize_t(kobj);
            if (k == -1 && PyErr_Occurred()) throw PythonError();
            if (k < 0 || k >= n) {
                PyErr_SetString(PyExc_IndexError, "a light's index out of range");
                throw PythonError();
            }
            assign(PyList_GET_ITEM(tls, k), id);
            PyObject* old = PyList_GET_ITEM(states, k);
            PyObject* state = same_or_new(libsumo::TrafficLight::getRedYellowGreenState(id), old);
            if (state == old) {
                Py_DECREF(state);
                continue;
            }
            PyList_SetItem(states, k, state);  // steals the new state, drops the old one
            if (PyList_Append(changed, kobj) < 0) throw PythonError();
        }
    });
    if (!ok) {
        Py_DECREF(changed);
        return nullptr;
    }
    return changed;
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

// each(ids, out): get(id) of each id into `out` (allowed_speeds: vehicle.getAllowedSpeed and
// lengths: vehicle.getLength of vehicles; lane_max_speeds: lane.getMaxSpeed of lanes).
template <double (*get)(const std::string&)>
PyObject* each(PyObject*, PyObject* args) {
    PyObject *ids, *out_obj;
    if (!PyArg_ParseTuple(args, "O!O", &PyList_Type, &ids, &out_obj)) return nullptr;
    const Py_ssize_t n = PyList_GET_SIZE(ids);
    Doubles out;
    if (!out.get(out_obj, n)) return nullptr;
    std::string id;
    const bool ok = guarded([&] {
        for (Py_ssize_t i = 0; i < n; ++i) {
            assign(PyList_GET_ITEM(ids, i), id);
            out.data[i] = get(id);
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
    {"read", read, METH_VARARGS, "read(ids, before, v, pos) -> (lanes, moved)"},
    {"others", others, METH_O, "others(slot) -> the vehicles on the road not in slot"},
    {"route_ids", route_ids, METH_VARARGS, "route_ids(ids, before) -> routes"},
    {"lane_max_speeds", each<libsumo::Lane::getMaxSpeed>, METH_VARARGS, "lane_max_speeds(lanes, out)"},
    {"light_states", light_states, METH_VARARGS, "light_states(tls, states, which) -> changed"},
    {"set_speeds", set_speeds, METH_VARARGS, "set_speeds(ids, v_next, sent) -> count"},
    {"allowed_speeds", each<libsumo::Vehicle::getAllowedSpeed>, METH_VARARGS,
     "allowed_speeds(ids, out)"},
    {"lengths", each<libsumo::Vehicle::getLength>, METH_VARARGS, "lengths(ids, out)"},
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
