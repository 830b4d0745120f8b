//! The one list of planners: the binding, the scenario schema and the command line read
//! their names from here.

/// Which family a planner belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Family {
    /// Chooses between the others by the instance (the rule in docs/mapf.md, "Which planner, when").
    Auto,
    /// The seed's method: candidate paths, timing in the coordination space.
    Coordination,
    /// Paths and timing planned together on the full grid graph.
    Mapf,
}

/// A planner's name, family and one-line summary.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PlannerInfo {
    pub name: &'static str,
    pub family: Family,
    pub summary: &'static str,
}

/// Every planner, the default first.
pub const PLANNERS: &[PlannerInfo] = &[
    PlannerInfo {
        name: "auto",
        family: Family::Auto,
        summary: "fixed-path coordination for small fleets, the MAPF planner beyond or where it fails",
    },
    PlannerInfo {
        name: "exact",
        family: Family::Coordination,
        summary: "A* in the coordination space: minimal makespan over all candidate combinations",
    },
    PlannerInfo {
        name: "lg",
        family: Family::Coordination,
        summary: "left greedy guided by the critical events of a monotone reference",
    },
    PlannerInfo {
        name: "lg2",
        family: Family::Coordination,
        summary: "greedy with backtracking out of pockets: fast, monotone",
    },
    PlannerInfo {
        name: "pp",
        family: Family::Coordination,
        summary: "prioritized velocity tuning on fixed paths, one robot at a time",
    },
    PlannerInfo {
        name: "mapf",
        family: Family::Mapf,
        summary: "LaCAM* configuration search with PIBT on the full grid, anytime",
    },
];

/// The planner called `name`, if there is one.
pub fn planner(name: &str) -> Option<&'static PlannerInfo> {
    PLANNERS.iter().find(|p| p.name == name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_unique_and_auto_comes_first() {
        assert_eq!(PLANNERS[0].family, Family::Auto);
        for (i, p) in PLANNERS.iter().enumerate() {
            assert_eq!(planner(p.name), Some(&PLANNERS[i]));
        }
        assert!(planner("cbs").is_none());
    }
}
