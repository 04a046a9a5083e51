//! The rules a number of a parameter table follows, each with the message that
//! a value breaking it gets: one wording for the scenario loader's checks and
//! for the checks of a parameter type of its own (`OlfatiSaberParams::errors`).

/// What is wrong with `x` unless it is finite.
pub(crate) fn finite(x: f64) -> Result<(), String> {
    match x.is_finite() {
        true => Ok(()),
        false => Err(format!("must be a finite number, got {x}")),
    }
}

/// What is wrong with `x` unless it is finite and above 0.
pub(crate) fn positive(x: f64) -> Result<(), String> {
    finite(x)?;
    match x > 0.0 {
        true => Ok(()),
        false => Err(format!("must be positive (> 0), got {x}")),
    }
}

/// What is wrong with `x` unless it is finite and not below 0.
pub(crate) fn non_negative(x: f64) -> Result<(), String> {
    finite(x)?;
    match x >= 0.0 {
        true => Ok(()),
        false => Err(format!("must be zero or positive, got {x}")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_rule_says_what_is_wrong() {
        assert_eq!(finite(f64::NAN), Err("must be a finite number, got NaN".into()));
        assert_eq!(positive(0.0), Err("must be positive (> 0), got 0".into()));
        assert_eq!(positive(f64::INFINITY), Err("must be a finite number, got inf".into()));
        assert_eq!(non_negative(-1.5), Err("must be zero or positive, got -1.5".into()));
        assert_eq!(
            (finite(-3.0), positive(1e-300), non_negative(0.0)),
            (Ok(()), Ok(()), Ok(()))
        );
    }
}
