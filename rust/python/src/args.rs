//! Scalar arguments read by hand, so that every bad one gets the project's error naming the
//! argument, its value and what is allowed: PyO3's own conversions accept `True` as a
//! number (bool is an int subclass), raise a bare `OverflowError` for `10**400` or `2**63`,
//! and leave the argument's name out of `str(e)`.

use crate::errors::{ArgumentTypeError, ParameterError, StateIndexError};
use pyo3::exceptions::PyOverflowError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyFloat, PyString};

/// Longest value shown in a message; a longer repr (`10**400` has 401 digits) is cut.
const SHOWN: usize = 40;

/// The value as the message shows it: its repr, cut to [`SHOWN`] characters.
pub fn shown(obj: &Bound<'_, PyAny>) -> String {
    let r = obj.repr().map_or_else(|_| "?".into(), |r| r.to_string());
    let count = r.chars().count();
    if count <= SHOWN {
        r
    } else {
        let head: String = r.chars().take(SHOWN - 8).collect();
        format!("{head}... ({count} characters)")
    }
}

/// The name of the object's type, for messages.
fn type_name(obj: &Bound<'_, PyAny>) -> String {
    obj.get_type()
        .name()
        .map_or_else(|_| "?".into(), |n| n.to_string())
}

/// `bool` or numpy's `bool_`: a truth value where a number or an index is meant.
pub fn is_bool(obj: &Bound<'_, PyAny>) -> bool {
    if obj.is_instance_of::<PyBool>() {
        return true;
    }
    let ty = obj.get_type();
    let module = ty
        .module()
        .map(|m| m.to_string())
        .unwrap_or_else(|_| String::new());
    module == "numpy" && matches!(type_name(obj).as_str(), "bool" | "bool_")
}

fn wrong_type(name: &str, obj: &Bound<'_, PyAny>, allowed: &str) -> PyErr {
    ArgumentTypeError::new_err(format!(
        "{name} = {} is not allowed: expected {allowed}, got {}",
        shown(obj),
        type_name(obj)
    ))
}

/// A bool where a number or an index is meant: `True` would pass for 1.
fn refused_bool(name: &str, obj: &Bound<'_, PyAny>, allowed: &str) -> PyErr {
    ArgumentTypeError::new_err(format!(
        "{name} = {} is not allowed: expected {allowed}, not a bool",
        shown(obj)
    ))
}

/// A real number (a float, an int or anything with `__float__`), never a bool; an int too
/// large for a float64 is a `ParameterError`, not an `OverflowError`.
pub fn real(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<f64> {
    // The common case first: a float (numpy.float64 is one).
    if let Ok(f) = obj.cast::<PyFloat>() {
        return Ok(f.value());
    }
    if is_bool(obj) {
        return Err(refused_bool(name, obj, "a real number"));
    }
    obj.extract::<f64>().map_err(|e| {
        if e.is_instance_of::<PyOverflowError>(obj.py()) {
            ParameterError::new_err(format!(
                "{name} = {} is not allowed: expected a real number of magnitude at most \
                 1.7976931348623157e+308 (a float64)",
                shown(obj)
            ))
        } else {
            wrong_type(name, obj, "a real number (float or int)")
        }
    })
}

/// Converters for arguments with a default (`#[pyo3(from_py_with = ...)]`: the default
/// applies when the argument is absent, the converter when it is given), one per name.
macro_rules! named {
    ($($f:ident => $conv:ident -> $t:ty),* $(,)?) => {
        $(
            pub fn $f(obj: &Bound<'_, PyAny>) -> PyResult<$t> {
                $conv(obj, stringify!($f))
            }
        )*
    };
}

named! {
    ts => real -> f64,
    lambda_sw => real -> f64,
    angle_offset => real -> f64,
    b => real -> f64,
    vdc => real -> f64,
    i_max => real -> f64,
    z1 => real -> f64,
    z2 => real -> f64,
    details => flag -> bool,
}

/// An integer (an int or anything with `__index__`), never a bool or a float: `Ok(None)`
/// when it is one but does not fit in an `i64` (out of any range the callers allow).
fn integer(obj: &Bound<'_, PyAny>, name: &str, allowed: &str) -> PyResult<Option<i64>> {
    if is_bool(obj) {
        return Err(refused_bool(name, obj, allowed));
    }
    match obj.extract::<i64>() {
        Ok(v) => Ok(Some(v)),
        Err(e) if e.is_instance_of::<PyOverflowError>(obj.py()) => Ok(None),
        Err(_) => Err(wrong_type(name, obj, allowed)),
    }
}

/// An integer in `lo..=hi`, or a `ParameterError` naming it with `allowed` (the range in
/// words).
pub fn int_in(
    obj: &Bound<'_, PyAny>,
    name: &str,
    lo: i64,
    hi: i64,
    allowed: &str,
) -> PyResult<i64> {
    match integer(obj, name, allowed)? {
        Some(v) if (lo..=hi).contains(&v) => Ok(v),
        _ => Err(ParameterError::new_err(format!(
            "{name} = {} is not allowed: expected {allowed}",
            shown(obj)
        ))),
    }
}

/// [`int_in`] of an optional argument: `default` when it is not given.
pub fn int_in_or(
    obj: Option<&Bound<'_, PyAny>>,
    default: i64,
    name: &str,
    (lo, hi): (i64, i64),
    allowed: &str,
) -> PyResult<i64> {
    obj.map_or(Ok(default), |o| int_in(o, name, lo, hi, allowed))
}

/// A switching-state index 0..=7 (spec §2), or a `StateIndexError` naming it.
pub fn state(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<u8> {
    const ALLOWED: &str = "an integer in 0..=7";
    match integer(obj, name, ALLOWED)? {
        Some(v) if (0..8).contains(&v) => Ok(v as u8),
        _ => Err(StateIndexError::new_err(format!(
            "{name} = {} is not a switching state: expected {ALLOWED}",
            shown(obj)
        ))),
    }
}

/// A `str` argument (an option name), or an `ArgumentTypeError` naming it.
pub fn text(obj: &Bound<'_, PyAny>, name: &str, allowed: &str) -> PyResult<String> {
    match obj.cast::<PyString>() {
        Ok(s) => Ok(s.to_cow()?.into_owned()),
        Err(_) => Err(wrong_type(name, obj, allowed)),
    }
}

/// A truth value: `bool` or numpy's `bool_` only (a flag such as `details`).
pub fn flag(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<bool> {
    if is_bool(obj) {
        obj.is_truthy()
    } else {
        Err(wrong_type(name, obj, "True or False"))
    }
}
