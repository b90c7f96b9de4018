//! A job file (`scara ctl run JOB.toml`): the keys of `[job]` at the top level, or a whole set
//! configuration whose `[job]` table is taken. Read by the client, which says what is wrong
//! naming the file and the key, and again by the planner, which trusts no client.

use config_rules::InvalidKey;
use toml::{Table, Value};
use trajectory_planner::JobConfig;

/// The job `text` holds, its own rules checked ([`JobConfig::validate`]); an error names the
/// key (`segment[2].to_m`) and the rule, or says why the text is no job.
pub fn job_from_toml(text: &str) -> Result<JobConfig, InvalidKey> {
    let mut table: Table = text.parse().map_err(|e: toml::de::Error| {
        InvalidKey::new("", format!("is not TOML: {}", e.message()))
    })?;
    let (table, within) = match table.remove("job") {
        Some(Value::Table(job)) => (job, "job."),
        Some(_) => return Err(InvalidKey::new("job", "must be a table of the job's keys")),
        None => (table, ""),
    };
    let job: JobConfig = serde_path_to_error::deserialize(Value::Table(table)).map_err(|e| {
        let (key, rule) = super::describe_serde_error(&e);
        InvalidKey::new(format!("{within}{key}"), rule)
    })?;
    job.validate().map_err(|e| match within {
        "" => e,
        _ => e.within("job"),
    })?;
    Ok(job)
}

#[cfg(test)]
mod tests {
    use super::*;

    const JOB: &str = r#"
        start_xy_m = [0.4, 0.15]
        elbow = "positive"
        max_speed_m_s = 0.2
        max_accel_m_s2 = 1.0

        [[segment]]
        kind = "line"
        to_m = [0.4, -0.15]
    "#;

    #[test]
    fn a_job_file_or_a_set_configuration_with_a_job_table() {
        let job = job_from_toml(JOB).expect("a job file");
        assert_eq!(job.segments.len(), 1);
        let set = format!(
            "[system]\nname = \"x\"\n[job]\n{}",
            JOB.replace("[[segment]]", "[[job.segment]]")
        );
        assert_eq!(job_from_toml(&set).expect("a set with [job]"), job);
    }

    #[test]
    fn errors_name_the_key() {
        let err = job_from_toml(&JOB.replace("max_speed_m_s = 0.2", "max_speed_m_s = -1"))
            .expect_err("negative speed");
        assert_eq!(err.key, "max_speed_m_s");
        let err = job_from_toml(&JOB.replace("to_m", "too_m")).expect_err("unknown key");
        assert!(err.key.starts_with("segment"), "{err}");
        let err = job_from_toml("start_xy_m = [").expect_err("not TOML");
        assert!(err.rule.starts_with("is not TOML"), "{err}");
        let err = job_from_toml("job = 3").expect_err("no table");
        assert_eq!(err.key, "job");
        let missing = job_from_toml(&JOB.replace("elbow = \"positive\"", "")).expect_err("missing");
        assert_eq!(missing.key, "elbow");
    }
}
