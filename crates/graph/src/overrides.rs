//! `--set node.param=value` overrides.

use std::fmt;
use std::str::FromStr;

/// A parameter override from the command line: `node.param=value`, where `value` is RON
/// (a bare word that is not valid RON, like `out/x.png`, is taken as a string).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Override {
    /// Node id.
    pub node: String,
    /// Parameter name.
    pub param: String,
    /// The value text.
    pub value: String,
}

impl FromStr for Override {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let (lhs, value) = s
            .split_once('=')
            .ok_or_else(|| format!("`{s}`: expected node.param=value"))?;
        let (node, param) = lhs
            .trim()
            .split_once('.')
            .ok_or_else(|| format!("`{s}`: expected node.param=value"))?;
        if node.is_empty() || param.is_empty() {
            return Err(format!("`{s}`: expected node.param=value"));
        }
        Ok(Override {
            node: node.to_string(),
            param: param.to_string(),
            value: value.trim().to_string(),
        })
    }
}

impl fmt::Display for Override {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}.{}={}", self.node, self.param, self.value)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses() {
        let o: Override = "solve.weight=375.0".parse().unwrap();
        assert_eq!(
            (o.node.as_str(), o.param.as_str(), o.value.as_str()),
            ("solve", "weight", "375.0")
        );
        let o: Override = "save.path=out/a=b.png".parse().unwrap();
        assert_eq!(o.value, "out/a=b.png");
        assert!("nodot=1".parse::<Override>().is_err());
        assert!("a.b".parse::<Override>().is_err());
    }
}
