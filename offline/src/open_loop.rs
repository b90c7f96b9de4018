//! The simulated plant driven by a voltage sequence (`scara plant open-loop`): for identification
//! (the paper's signal-compression step) and for checking the model.
//!
//! Input CSV: header `t,u1,u2`, one row per tick (t = k × period), each voltage held over its tick.
//! Output CSV: header `t,q1,q2,qd1,qd2`, the measured joint state (as the encoders report it),
//! one row per tick starting at the path's initial configuration plus
//! `plant.sim.initial_offset_rad`, at rest: row k is the state at t_k, before input row k acts,
//! and a last row gives the state after the final input.

use std::io::{BufRead, Write};

use nalgebra::Vector2;
use plant_sim::ScaraPlant;

/// Why the input cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum OpenLoopError {
    /// Reading or writing failed.
    #[error("{0}")]
    Io(#[from] std::io::Error),
    /// The input is malformed.
    #[error("line {line}: {problem}")]
    Input {
        /// 1-based line of the input.
        line: usize,
        /// What is wrong.
        problem: String,
    },
}

/// One input row: a voltage per axis, held over one tick.
pub type VoltageRow = [f64; 2];

/// Reads `t,u1,u2` rows, checking that t advances by one period per row.
pub fn read_input(input: impl BufRead, period_s: f64) -> Result<Vec<VoltageRow>, OpenLoopError> {
    let mut rows = Vec::new();
    let mut lines = input.lines();
    let header = lines.next().transpose()?.unwrap_or_default();
    let header: Vec<&str> = header.split(',').map(str::trim).collect();
    if header != ["t", "u1", "u2"] {
        return Err(OpenLoopError::Input {
            line: 1,
            problem: format!("the header must be `t,u1,u2` (got `{}`)", header.join(",")),
        });
    }
    for (i, line) in lines.enumerate() {
        let line_no = i + 2;
        let line = line?;
        if line.trim().is_empty() {
            continue;
        }
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        if fields.len() != 3 {
            return Err(OpenLoopError::Input {
                line: line_no,
                problem: format!("expected 3 columns `t,u1,u2`, found {}", fields.len()),
            });
        }
        let mut values = [0.0; 3];
        for (k, (name, field)) in ["t", "u1", "u2"].iter().zip(&fields).enumerate() {
            values[k] = field
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| OpenLoopError::Input {
                    line: line_no,
                    problem: format!("`{name}` must be a finite number (got `{field}`)"),
                })?;
        }
        let expected_t = rows.len() as f64 * period_s;
        if (values[0] - expected_t).abs() > 0.5 * period_s {
            return Err(OpenLoopError::Input {
                line: line_no,
                problem: format!(
                    "`t` = {} but row {} must be at t = {expected_t} (one row per {period_s} s tick)",
                    values[0],
                    rows.len()
                ),
            });
        }
        rows.push([values[1], values[2]]);
    }
    Ok(rows)
}

/// Drives `plant` with `inputs` and writes the measured state, one row per tick.
pub fn run(
    plant: &mut ScaraPlant,
    inputs: &[VoltageRow],
    period_s: f64,
    out: &mut impl Write,
) -> std::io::Result<()> {
    writeln!(out, "t,q1,q2,qd1,qd2")?;
    let write_state = |plant: &ScaraPlant, k: usize, out: &mut dyn Write| {
        let m = plant.measurement();
        writeln!(
            out,
            "{},{},{},{},{}",
            k as f64 * period_s,
            m.q_rad.x,
            m.q_rad.y,
            m.qd_rad_s.x,
            m.qd_rad_s.y
        )
    };
    write_state(plant, 0, out)?;
    for (k, u) in inputs.iter().enumerate() {
        plant.advance(Vector2::new(u[0], u[1]));
        write_state(plant, k + 1, out)?;
    }
    Ok(())
}
