//! Numbers in messages and summaries, in short form: at most four significant digits, with an
//! exponent outside `[1e-3, 1e5)` (`2.5e-141`, not a 141-digit decimal; `0.05`, not
//! `5.000e-2`).

/// `x` with at most four significant digits.
pub fn short(x: f64) -> String {
    if x == 0.0 {
        return "0".into();
    }
    if !x.is_finite() {
        return if x.is_nan() {
            "NaN".into()
        } else if x > 0.0 {
            "inf".into()
        } else {
            "-inf".into()
        };
    }
    let a = x.abs();
    if (1e-3..1e5).contains(&a) {
        let decimals = (3 - a.log10().floor() as i32).max(0) as usize;
        let s = format!("{x:.decimals$}");
        let s = if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        };
        if s == "-0" {
            "0".into()
        } else {
            s
        }
    } else {
        let s = format!("{x:.3e}");
        // 2.500e-141 -> 2.5e-141
        match s.split_once('e') {
            Some((m, e)) => {
                let m = if m.contains('.') {
                    m.trim_end_matches('0').trim_end_matches('.')
                } else {
                    m
                };
                format!("{m}e{e}")
            }
            None => s,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::short;

    #[test]
    fn short_form() {
        assert_eq!(short(2.5e-141), "2.5e-141");
        assert_eq!(short(0.05), "0.05");
        assert_eq!(short(1.0), "1");
        assert_eq!(short(200.0), "200");
        assert_eq!(short(3.07412), "3.074");
        assert_eq!(short(12345.6), "12346");
        assert_eq!(short(2e7), "2e7");
        assert_eq!(short(1.23456e8), "1.235e8");
        assert_eq!(short(-0.000123), "-1.23e-4");
        assert_eq!(short(0.1 + 0.2), "0.3");
        assert_eq!(short(f64::NAN), "NaN");
    }
}
