//! The paper's three runs of section V, as shipped in `scenarios/`.

/// One of the paper's three runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum PaperRun {
    /// Figs. 6-7: four robots link up and pass one obstacle.
    Fig6_7,
    /// Figs. 8-9: a basic swarm of three, and R4 finds it past two obstacles.
    Fig8_9,
    /// Fig. 10: a basic swarm of five, and R6 and R7 find it.
    Fig10,
}

impl PaperRun {
    /// The three runs, in the order of the report.
    pub const ALL: [PaperRun; 3] = [PaperRun::Fig6_7, PaperRun::Fig8_9, PaperRun::Fig10];

    /// The scenario file's stem in `scenarios/`, e.g. `paper_fig6_7`.
    pub fn stem(self) -> &'static str {
        match self {
            PaperRun::Fig6_7 => "paper_fig6_7",
            PaperRun::Fig8_9 => "paper_fig8_9",
            PaperRun::Fig10 => "paper_fig10",
        }
    }

    /// The scenario file's name in `scenarios/`, e.g. `paper_fig6_7.toml`.
    pub fn scenario_file(self) -> String {
        format!("{}.toml", self.stem())
    }

    /// The paper's figures, e.g. `Figs. 6-7`.
    pub fn figures(self) -> &'static str {
        match self {
            PaperRun::Fig6_7 => "Figs. 6-7",
            PaperRun::Fig8_9 => "Figs. 8-9",
            PaperRun::Fig10 => "Fig. 10",
        }
    }

    /// The basic swarm is robots R1..R`core`; the rest are the free robots whose effect on
    /// the swarm's path is measured (none for Figs. 6-7).
    pub fn core(self) -> usize {
        match self {
            PaperRun::Fig6_7 => 4,
            PaperRun::Fig8_9 => 3,
            PaperRun::Fig10 => 5,
        }
    }

    /// The figures shown in the report: (figure name of `swarmfind plot`, caption).
    pub fn plots(self) -> &'static [(&'static str, &'static str)] {
        match self {
            PaperRun::Fig6_7 => &[
                ("distances", "distance between robots over time (the paper's Fig. 6)"),
                ("trajectories", "paths past the obstacle (the paper's Fig. 7)"),
            ],
            PaperRun::Fig8_9 => &[
                ("distances", "distance between robots over time (the paper's Fig. 8)"),
                (
                    "trajectories",
                    "R4 finds the swarm past the obstacles (the paper's Fig. 9)",
                ),
            ],
            PaperRun::Fig10 => &[("trajectories", "R6 and R7 find the basic swarm (the paper's Fig. 10)")],
        }
    }

    /// The file name of figure `name` (one of [`PaperRun::plots`]) beside the report.
    pub fn figure_file(self, name: &str) -> String {
        format!("{}-{name}.png", self.stem())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_and_files() {
        let stems: Vec<&str> = PaperRun::ALL.iter().map(|p| p.stem()).collect();
        assert_eq!(stems, ["paper_fig6_7", "paper_fig8_9", "paper_fig10"]);
        assert_eq!(PaperRun::Fig8_9.scenario_file(), "paper_fig8_9.toml");
        assert_eq!(
            PaperRun::Fig10.figure_file("trajectories"),
            "paper_fig10-trajectories.png"
        );
        // The free robots: none in Figs. 6-7 (four robots), R4 in Figs. 8-9, R6 and R7 in Fig. 10.
        let cores: Vec<usize> = PaperRun::ALL.iter().map(|p| p.core()).collect();
        assert_eq!(cores, [4, 3, 5]);
    }
}
