//! A configuration layer written by a command (`scara identify`, `scara design`, `scara tune`):
//! comment lines saying what wrote it, `extends` naming the configuration it lies over (relative
//! to the layer's own directory, as `extends` is read), then its tables. Loading the layer is
//! loading that configuration with the tables over it.

use std::path::{Component, Path, PathBuf};

use toml::Table;

/// The text of the layer at `out` over the configuration `base`: `header` as `#` lines, the
/// `extends`, the tables of `body`.
pub fn layer_text(header: &[String], out: &Path, base: &Path, body: &Table) -> String {
    let mut text = String::new();
    for line in header {
        text.push_str("# ");
        text.push_str(line);
        text.push('\n');
    }
    let dir = out.parent().unwrap_or_else(|| Path::new(""));
    let extends = relative_to(base, dir);
    let extends = toml::Value::String(extends.to_string_lossy().into_owned());
    text.push_str(&format!("extends = {extends}\n\n"));
    text.push_str(&toml::to_string(body).unwrap_or_default());
    text
}

/// `target` as a path relative to the directory `dir` (both made absolute against the working
/// directory first): what an `extends` in a file of `dir` must say to name `target`.
pub fn relative_to(target: &Path, dir: &Path) -> PathBuf {
    let absolute = |p: &Path| {
        let p = std::path::absolute(p).unwrap_or_else(|_| p.to_owned());
        std::fs::canonicalize(&p).unwrap_or(p)
    };
    let (target, dir) = (absolute(target), absolute(dir));
    let t: Vec<Component<'_>> = target.components().collect();
    let d: Vec<Component<'_>> = dir.components().collect();
    let common = t.iter().zip(&d).take_while(|(a, b)| a == b).count();
    let mut rel = PathBuf::new();
    for _ in common..d.len() {
        rel.push("..");
    }
    for c in &t[common..] {
        rel.push(c.as_os_str());
    }
    rel
}

/// `x` rounded to `digits` significant digits (for readable numbers in a written layer).
pub fn significant(x: f64, digits: i32) -> f64 {
    if x == 0.0 || !x.is_finite() {
        return x;
    }
    let scale = 10f64.powi(digits - 1 - x.abs().log10().floor() as i32);
    (x * scale).round() / scale
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn extends_is_relative_to_the_layers_directory() {
        assert_eq!(
            relative_to(Path::new("/a/b/c.toml"), Path::new("/a/d/e")),
            PathBuf::from("../../b/c.toml")
        );
        assert_eq!(
            relative_to(Path::new("/a/b/c.toml"), Path::new("/a/b")),
            PathBuf::from("c.toml")
        );
        assert_eq!(
            relative_to(Path::new("/w/f.toml"), Path::new("/tmp/a/b")),
            PathBuf::from("../../../w/f.toml")
        );
        let mut body = Table::new();
        body.insert("x".into(), toml::Value::Float(1.5));
        let text = layer_text(
            &["made by a test".into()],
            Path::new("/a/out.toml"),
            Path::new("/a/configs/in.toml"),
            &body,
        );
        assert_eq!(
            text,
            "# made by a test\nextends = \"configs/in.toml\"\n\nx = 1.5\n"
        );
        assert_eq!(significant(0.2177734, 4), 0.2178);
        assert_eq!(significant(-1234.5, 3), -1230.0);
    }
}
