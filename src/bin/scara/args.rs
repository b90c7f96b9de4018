//! Value parsers shared by the subcommands' flags: each refuses what no run can use, and clap's
//! error names the flag, the rule and the value.

use std::net::SocketAddr;

/// Longest `--duration` of any command (s): a week, far past a shift.
pub const MAX_DURATION_S: f64 = 7.0 * 24.0 * 3600.0;

/// Most back-and-forth `--cycles` (one cycle of the paper's path is 6 s: 100 000 is a week).
pub const MAX_CYCLES: i64 = 100_000;

/// A number of seconds in `(0, MAX_DURATION_S]`.
pub fn duration_s(s: &str) -> Result<f64, String> {
    let v: f64 = s
        .parse()
        .map_err(|_| format!("must be a number of seconds (got {s:?})"))?;
    if v.is_finite() && v > 0.0 && v <= MAX_DURATION_S {
        Ok(v)
    } else {
        Err(format!(
            "must be a positive number of seconds, at most {MAX_DURATION_S} (a week)"
        ))
    }
}

/// A wait in seconds in `[0, 600]`.
pub fn wait_s(s: &str) -> Result<f64, String> {
    let v: f64 = s
        .parse()
        .map_err(|_| format!("must be a number of seconds (got {s:?})"))?;
    if (0.0..=600.0).contains(&v) {
        Ok(v)
    } else {
        Err("must be a number of seconds in [0, 600]".into())
    }
}

/// A time per controller step in nanoseconds, in `(0, 1e9]` (a step of a second would miss a
/// thousand ticks: no target of any use lies beyond).
pub fn step_ns(s: &str) -> Result<f64, String> {
    let v: f64 = s
        .parse()
        .map_err(|_| format!("must be a number of nanoseconds (got {s:?})"))?;
    if v.is_finite() && v > 0.0 && v <= 1e9 {
        Ok(v)
    } else {
        Err("must be a positive number of nanoseconds, at most 1e9 (a second)".into())
    }
}

/// A system name, as `system.name` allows it.
pub fn system_name(s: &str) -> Result<String, String> {
    scara::config::SystemSection::check_name(s)?;
    Ok(s.to_owned())
}

/// An IP address and a port other than 0 (a peer or a socket the other side must find).
pub fn socket_addr(s: &str) -> Result<String, String> {
    let addr: SocketAddr = s
        .parse()
        .map_err(|_| "must be an IP address and port such as 127.0.0.1:47000".to_owned())?;
    if addr.port() == 0 {
        return Err("must name a port other than 0".into());
    }
    Ok(s.to_owned())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parsers_accept_and_refuse() {
        assert_eq!(duration_s("5"), Ok(5.0));
        for bad in ["0", "-1", "nan", "inf", "1e300", "x"] {
            assert!(duration_s(bad).is_err(), "{bad}");
        }
        assert_eq!(wait_s("0"), Ok(0.0));
        assert!(wait_s("nan").is_err());
        assert_eq!(step_ns("300"), Ok(300.0));
        for bad in ["0", "-1", "nan", "inf", "2e9", "x"] {
            assert!(step_ns(bad).is_err(), "{bad}");
        }
        assert!(system_name("scara-2").is_ok());
        assert!(system_name("../../x").is_err());
        assert!(socket_addr("127.0.0.1:47000").is_ok());
        assert!(socket_addr("127.0.0.1:0").is_err());
        assert!(socket_addr("localhost:1").is_err());
    }
}
