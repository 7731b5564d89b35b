use serde::{Deserialize, Serialize};

/// The paper's four object categories.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Category {
    /// A bottle: body, shoulder, neck and cap.
    Bottle,
    /// A thin-walled bowl with a concave interior and a foot.
    Bowl,
    /// A closed cylindrical can.
    Can,
    /// A hollow mug with a handle.
    Mug,
}

impl Category {
    /// All categories, in a fixed order.
    pub const ALL: [Category; 4] = [Category::Bottle, Category::Bowl, Category::Can, Category::Mug];

    /// The lowercase name used in files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Category::Bottle => "bottle",
            Category::Bowl => "bowl",
            Category::Can => "can",
            Category::Mug => "mug",
        }
    }
}

impl std::fmt::Display for Category {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Category {
    type Err = super::ObjectError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Category::ALL
            .into_iter()
            .find(|c| c.name() == s)
            .ok_or_else(|| super::ObjectError::UnknownCategory(s.to_string()))
    }
}
