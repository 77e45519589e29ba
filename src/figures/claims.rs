//! A thesis claim as a test on a paired number: it holds where the
//! number's 95 % interval lies wholly on the claimed side, does not hold
//! where it lies wholly on the other, and is not resolved at n otherwise
//! (the claims tables of p1-seeds and p3-f8).

/// The side of a threshold a claim puts its number on.
#[derive(Clone, Copy)]
pub enum Side {
    Above(f64),
    Below(f64),
    Within(f64),
}

impl Side {
    pub fn verdict(self, lo: f64, hi: f64, n: usize) -> String {
        let (holds, fails) = match self {
            Side::Above(x) => (lo > x, hi < x),
            Side::Below(x) => (hi < x, lo > x),
            Side::Within(x) => (lo > -x && hi < x, lo > x || hi < -x),
        };
        if holds {
            "holds".into()
        } else if fails {
            "does not hold".into()
        } else {
            format!("not resolved at n = {n}")
        }
    }
    pub fn text(self) -> String {
        match self {
            Side::Above(x) => format!("> {x}"),
            Side::Below(x) => format!("< {x}"),
            Side::Within(x) => format!("within ±{x}"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Side;

    #[test]
    fn a_claim_holds_only_where_its_whole_interval_does() {
        assert_eq!(Side::Above(0.0).verdict(0.1, 0.3, 5), "holds");
        assert_eq!(Side::Above(0.0).verdict(-0.3, -0.1, 5), "does not hold");
        assert_eq!(
            Side::Above(0.0).verdict(-0.1, 0.3, 5),
            "not resolved at n = 5"
        );
        assert_eq!(Side::Below(0.0).verdict(-0.3, -0.1, 5), "holds");
        assert_eq!(Side::Below(0.0).verdict(0.1, 0.3, 3), "does not hold");
        assert_eq!(Side::Within(0.01).verdict(-0.005, 0.009, 5), "holds");
        assert_eq!(Side::Within(0.01).verdict(0.011, 0.02, 5), "does not hold");
        assert_eq!(
            Side::Within(0.01).verdict(0.005, 0.02, 5),
            "not resolved at n = 5"
        );
        // A NaN interval (one seed) resolves nothing.
        assert_eq!(
            Side::Above(0.0).verdict(f64::NAN, f64::NAN, 1),
            "not resolved at n = 1"
        );
    }
}
