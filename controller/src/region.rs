//! Where an axis is in its phase plane, as the control law sees it; reported every tick.

use serde::{Deserialize, Serialize};

/// The part of the law that produced an axis' output this tick.
///
/// The [`code`](Region::code) and [`name`](Region::name) are stable: they go on the bus and into
/// CSV traces. Never renumber; add new regions at the end.
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    Hash,
    Serialize,
    Deserialize,
    strum::IntoStaticStr,
    strum::EnumString,
    strum::EnumIter,
)]
#[repr(u8)]
pub enum Region {
    /// Sliding law outside every dead zone: ψf with the full M1 (Eq. 4).
    #[serde(rename = "outside")]
    #[strum(serialize = "outside")]
    Outside = 0,
    /// Two-dead-zone SMC, outer zone: D ≤ eps1, M1 = `m1_eps1_v`.
    #[serde(rename = "dead-zone-1")]
    #[strum(serialize = "dead-zone-1")]
    DeadZone1 = 1,
    /// Two-dead-zone SMC, inner zone: D ≤ eps2, M1 = `m1_eps2_v`.
    #[serde(rename = "dead-zone-2")]
    #[strum(serialize = "dead-zone-2")]
    DeadZone2 = 2,
    /// Fuzzy-SMC inside its dead zone: ψfuzzy replaces ψf (Eq. 11).
    #[serde(rename = "fuzzy")]
    #[strum(serialize = "fuzzy")]
    Fuzzy = 3,
    /// Axis 2 under proportional control, before the hierarchy lets it slide.
    #[serde(rename = "proportional")]
    #[strum(serialize = "proportional")]
    Proportional = 4,
    /// PD + feed-forward baseline.
    #[serde(rename = "pd")]
    #[strum(serialize = "pd")]
    Pd = 5,
}

impl Region {
    /// Every region, in code order.
    pub const ALL: [Region; 6] = [
        Region::Outside,
        Region::DeadZone1,
        Region::DeadZone2,
        Region::Fuzzy,
        Region::Proportional,
        Region::Pd,
    ];

    /// The stable wire code.
    pub fn code(self) -> u8 {
        self as u8
    }

    /// The region of a wire code; `None` for a code no region has.
    pub fn from_code(code: u8) -> Option<Self> {
        Self::ALL.into_iter().find(|r| r.code() == code)
    }

    /// The region of a [`name`](Region::name); `None` for a name no region has.
    pub fn from_name(name: &str) -> Option<Self> {
        name.parse().ok()
    }

    /// The stable name (the serde spelling too): `outside`, `dead-zone-1`, `dead-zone-2`, `fuzzy`,
    /// `proportional`, `pd`.
    pub fn name(self) -> &'static str {
        self.into()
    }

    /// Whether the region is a dead zone around the switching line: `DeadZone1`, `DeadZone2` or
    /// `Fuzzy`.
    pub fn is_dead_zone(self) -> bool {
        matches!(self, Region::DeadZone1 | Region::DeadZone2 | Region::Fuzzy)
    }
}

impl std::fmt::Display for Region {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn codes_round_trip_and_are_stable() {
        let expected = [
            (0, "outside"),
            (1, "dead-zone-1"),
            (2, "dead-zone-2"),
            (3, "fuzzy"),
            (4, "proportional"),
            (5, "pd"),
        ];
        for (region, (code, name)) in Region::ALL.into_iter().zip(expected) {
            assert_eq!(region.code(), code);
            assert_eq!(region.name(), name);
            assert_eq!(Region::from_code(code), Some(region));
            assert_eq!(Region::from_name(name), Some(region));
        }
        for code in 6..=u8::MAX {
            assert_eq!(Region::from_code(code), None);
        }
        assert_eq!(Region::from_name("dead-zone1"), None);
        assert_eq!(Region::from_name("Outside"), None);
    }

    #[test]
    fn all_is_every_variant_in_code_order() {
        use strum::IntoEnumIterator;
        assert_eq!(Region::iter().collect::<Vec<_>>(), Region::ALL.to_vec());
    }

    #[test]
    fn serde_spelling_is_the_name() {
        #[derive(Serialize, Deserialize, PartialEq, Debug)]
        struct Row {
            region: Region,
        }
        for region in Region::ALL {
            let text = toml::to_string(&Row { region }).expect("serializes");
            assert_eq!(text.trim(), format!("region = \"{}\"", region.name()));
            assert_eq!(
                toml::from_str::<Row>(&text).expect("parses"),
                Row { region }
            );
        }
    }

    #[test]
    fn dead_zones_are_the_three_zone_regions() {
        let zones: Vec<Region> = Region::ALL
            .into_iter()
            .filter(|r| r.is_dead_zone())
            .collect();
        assert_eq!(zones, [Region::DeadZone1, Region::DeadZone2, Region::Fuzzy]);
    }
}
