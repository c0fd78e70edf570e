//! Scene-file errors: one line, `PATH:LINE:COL: message`, saying what was expected.
use std::fmt;
use std::ops::Range;

#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SceneError {
    pub path: String,
    /// 1-based; 0 when the error has no position (a missing file).
    pub line: usize,
    pub col: usize,
    pub message: String,
}

impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.line == 0 {
            write!(f, "{}: {}", self.path, self.message)
        } else {
            write!(f, "{}:{}:{}: {}", self.path, self.line, self.col, self.message)
        }
    }
}

impl std::error::Error for SceneError {}

/// 1-based line and column (in characters) of byte `offset` in `text`.
pub fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = &text[..text.floor_char_boundary(offset)];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

impl SceneError {
    pub fn at(path: &str, text: &str, span: Option<Range<usize>>, message: impl Into<String>) -> Self {
        let (line, col) = span.map_or((1, 1), |s| line_col(text, s.start));
        SceneError { path: path.to_string(), line, col, message: message.into() }
    }

    pub fn file(path: &str, message: impl Into<String>) -> Self {
        SceneError { path: path.to_string(), line: 0, col: 0, message: message.into() }
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn line_col_counts_from_one() {
        let t = "a = 1\nbb = 2\n";
        assert_eq!(super::line_col(t, 0), (1, 1));
        assert_eq!(super::line_col(t, 6), (2, 1));
        assert_eq!(super::line_col(t, 9), (2, 4));
        assert_eq!(super::line_col(t, 999), (3, 1));
    }
}

impl From<SceneError> for crate::error::EngineError {
    fn from(e: SceneError) -> Self {
        crate::error::EngineError::Scene(Box::new(e))
    }
}
