//! The last value of a function of ν, kept for a repeat call at the same ν.

/// `f(ν)` for the ν of the last call, so that a call at the same ν again is free.
///
/// DOP853 evaluates the right-hand side twice at ν + h in every accepted step: its last
/// stage, and the derivative at the new state that the next step and the dense output
/// start from. The inputs that depend on ν alone (G̃, the orbit's sin ν and cos ν, a
/// periodic force, the prescribed S and L) are the same both times, so keeping the last
/// one computes them 15 times a step instead of 16, with the same values to the bit.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Last<T, F> {
    f: F,
    last: Option<(u64, T)>,
}

impl<T: Copy, F: FnMut(f64) -> T> Last<T, F> {
    /// Nothing kept yet.
    pub(crate) fn new(f: F) -> Self {
        Self { f, last: None }
    }

    /// f(ν), computed unless ν is, bit for bit, the ν of the last call.
    #[inline]
    pub(crate) fn at(&mut self, nu: f64) -> T {
        match self.last {
            Some((bits, v)) if bits == nu.to_bits() => v,
            _ => {
                let v = (self.f)(nu);
                self.last = Some((nu.to_bits(), v));
                v
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A repeat call returns the kept value without calling f; any other ν calls it.
    #[test]
    fn repeats_are_free_and_others_are_not() {
        let calls = std::cell::Cell::new(0);
        let mut g = Last::new(|nu: f64| {
            calls.set(calls.get() + 1);
            2.0 * nu
        });
        assert_eq!(g.at(1.0), 2.0);
        assert_eq!(g.at(1.0), 2.0);
        assert_eq!(g.at(1.5), 3.0);
        assert_eq!(g.at(1.0), 2.0);
        // -0.0 and 0.0 are different arguments to f, so they are not confused.
        assert_eq!(g.at(0.0), 0.0);
        assert!(g.at(-0.0).is_sign_negative());
        assert_eq!(calls.get(), 5);
    }
}
