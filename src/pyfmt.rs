//! Floats printed the way Python's `repr` prints them (shortest round-trip digits, scientific
//! notation below 1e-4 and from 1e16 on, `1e-05` style exponents), so `ftql replay` output can be
//! diffed line for line against a Gymnasium recording.
//!
//! ```
//! use ftql::pyfmt::py_repr;
//! assert_eq!(py_repr(0.0), "0.0");
//! assert_eq!(py_repr(-1.0), "-1.0");
//! assert_eq!(py_repr(-8.55442639619531e-05), "-8.55442639619531e-05");
//! assert_eq!(py_repr(0.0001), "0.0001");
//! assert_eq!(py_repr(1e16), "1e+16");
//! assert_eq!(py_repr(123.5), "123.5");
//! ```

/// Python's `repr(float)`.
pub fn py_repr(x: f64) -> String {
    if x.is_nan() {
        return "nan".into();
    }
    if x.is_infinite() {
        return if x > 0.0 { "inf".into() } else { "-inf".into() };
    }
    // Rust's `{:e}` gives the shortest round-trip digits: "-8.55442639619531e-5", "1e0".
    let s = format!("{x:e}");
    let (mant, exp) = s.split_once('e').expect("{:e} has an exponent");
    let exp: i32 = exp.parse().expect("exponent is an integer");
    let (sign, mant) = match mant.strip_prefix('-') {
        Some(m) => ("-", m),
        None => ("", mant),
    };
    let digits: String = mant.chars().filter(|c| *c != '.').collect();
    let mut out = String::from(sign);
    if !(-4..16).contains(&exp) {
        out.push_str(&digits[..1]);
        if digits.len() > 1 {
            out.push('.');
            out.push_str(&digits[1..]);
        }
        out.push_str(&format!(
            "e{}{:02}",
            if exp < 0 { '-' } else { '+' },
            exp.abs()
        ));
    } else if exp >= 0 {
        let int_len = exp as usize + 1;
        if digits.len() <= int_len {
            out.push_str(&digits);
            out.push_str(&"0".repeat(int_len - digits.len()));
            out.push_str(".0");
        } else {
            out.push_str(&digits[..int_len]);
            out.push('.');
            out.push_str(&digits[int_len..]);
        }
    } else {
        out.push_str("0.");
        out.push_str(&"0".repeat((-exp - 1) as usize));
        out.push_str(&digits);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::py_repr;

    #[test]
    fn matches_python_on_edge_cases() {
        for (x, want) in [
            (-0.0, "-0.0"),
            (1e15, "1000000000000000.0"),
            (1.5e-5, "1.5e-05"),
            (-0.0013809435484091821, "-0.0013809435484091821"),
            (0.1, "0.1"),
            (1e100, "1e+100"),
            (2.5e-300, "2.5e-300"),
            (f64::NAN, "nan"),
            (f64::NEG_INFINITY, "-inf"),
        ] {
            assert_eq!(py_repr(x), want);
        }
    }

    #[test]
    fn round_trips() {
        let mut x = 1.234_567_890_123_456_7e-7;
        for _ in 0..60 {
            assert_eq!(py_repr(x).parse::<f64>().unwrap(), x);
            x *= -3.7;
        }
    }
}
