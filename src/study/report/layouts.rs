//! The report's figures drawn from several cases, in the paper's layout.

use std::path::{Path, PathBuf};

use super::super::case_state::read_rows;
use crate::error::Result;
use crate::output::plot::{self, Curve, Panel};
use crate::run::Sample;

/// Figures drawn from several cases, in the paper's layout: (file stem,
/// title, panels of (panel title, cases)).
pub(crate) type Layout = (
    &'static str,
    &'static str,
    &'static [(&'static str, &'static [&'static str])],
);

pub(crate) const LAYOUTS: &[Layout] = &[
    (
        "fig15",
        "Figure 15: reduced mastic, stress (solid) and damage (dashed)",
        &[
            ("(a) GK-Brittle", &["reduced_gk_brittle"]),
            (
                "(b) GK-Bilinear",
                &["reduced_gk_bilinear", "reduced_gk_bilinear_fast"],
            ),
        ],
    ),
    (
        "fig18",
        "Figure 18: full against reduced mastic",
        &[
            (
                "(a) GK-Brittle",
                &[
                    "reduced_gk_brittle",
                    "full_gk_brittle",
                    "full_gk_brittle_fast",
                ],
            ),
            (
                "(b) GK-Bilinear",
                &[
                    "reduced_gk_bilinear",
                    "full_gk_bilinear",
                    "full_gk_bilinear_16dt",
                ],
            ),
        ],
    ),
    (
        "fig20",
        "Figure 20: asphalt mixture",
        &[
            ("(a) GK-Brittle", &["case1", "case1_fast", "case2"]),
            (
                "(b) GK-Bilinear",
                &["case3", "case4", "case4_fast", "case4_8dt"],
            ),
        ],
    ),
    (
        "fig25",
        "Figure 25: fine-tuned mixture",
        &[
            (
                "(a) GK-Brittle",
                &["case1", "case1_fast", "case1a", "case1a_8dt"],
            ),
            (
                "(b) GK-Bilinear",
                &["case4", "case4_fast", "case4_8dt", "case4a", "case4b"],
            ),
        ],
    ),
];

/// Draw the layouts whose cases have curves; returns the files drawn.
pub(crate) fn draw_layouts(root: &Path, img: &Path) -> Result<Vec<(String, PathBuf)>> {
    let mut drawn = Vec::new();
    for (stem, title, panels) in LAYOUTS {
        let mut ps = Vec::new();
        let mut any = false;
        for (ptitle, ids) in *panels {
            let mut curves = Vec::new();
            for id in *ids {
                let rows = read_rows(&root.join(id));
                if rows.is_empty() {
                    continue;
                }
                any = true;
                curves.push(Curve {
                    label: id.to_string(),
                    samples: rows
                        .iter()
                        .map(|r| Sample {
                            time_s: 0.0,
                            strain: r.strain,
                            stress_pa: r.stress_gross_pa,
                            damage: r.damage_all,
                        })
                        .collect(),
                });
            }
            ps.push(Panel {
                title: ptitle.to_string(),
                curves,
            });
        }
        if any {
            crate::io::create_dir(img)?;
            let path = img.join(format!("{stem}.png"));
            plot::panels(&path, title, &ps, (700, 520))?;
            drawn.push((title.to_string(), path));
        }
    }
    Ok(drawn)
}
