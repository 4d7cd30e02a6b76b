//! The tests of `gkdem reproduce`: case selection, case states, the
//! report's cells and sections on hand-made folders.

use std::path::Path;

use super::{select, CaseState};
use crate::run::Sample;
use crate::study::case_state::{contained, pace_of, sampled_peak, Row};
use crate::study::cases::{case, cases, Case, Compare, Kind, Metric, PaperValue, Relation};
use crate::study::report::area::area_section;
use crate::study::report::damping::damping_section;
use crate::study::report::fast::{fast_section, stress_at};
use crate::study::report::scatter::{past_peak, scatter_section, stop_fraction};
use crate::study::report::thickness::crack_through;
use crate::study::report::{compare_cells, rel};

/// A sampled curve of (strain, gross stress) points, the net stress
/// 1.5× the gross.
fn rows(points: &[(f64, f64)]) -> Vec<Row> {
    points
        .iter()
        .map(|&(strain, stress_gross_pa)| Row {
            strain,
            stress_gross_pa,
            stress_net_pa: 1.5 * stress_gross_pa,
            ..Row::default()
        })
        .collect()
}

/// The cases that stop at 0.4 % run a faster setting (a Δt and a
/// mass scaling) and that end strain.
#[test]
fn the_cases_to_0_4_are_a_faster_setting_and_the_end_strain() {
    for id in ["case1a", "case4_fast", "case4a_8dt"] {
        let case = case(id).expect(id);
        assert!(
            case.set.iter().any(|s| s == "time.end_strain=0.004"),
            "{id}"
        );
        assert!(case.set.iter().any(|s| s.starts_with("time.dt=")), "{id}");
        assert!(
            case.set.iter().any(|s| s.starts_with("time.mass_scaling=")),
            "{id}"
        );
    }
}

/// A running case's line gives its pace and time left from its
/// `progress.json`, and says nothing of them when the file is absent
/// or unreadable.
#[test]
fn a_running_case_shows_its_pace_from_its_progress_file() {
    let dir = tempfile::tempdir().unwrap();
    assert_eq!(pace_of(dir.path()), None);
    let file = dir.path().join(crate::run::PROGRESS_FILE);
    std::fs::write(&file, "{not json").unwrap();
    assert_eq!(pace_of(dir.path()), None);
    std::fs::write(&file, r#"{"steps_per_s": 770.4, "seconds_left": 3725.0}"#).unwrap();
    let pace = pace_of(dir.path());
    assert_eq!(pace, Some((770.4, Some(3725.0))));
    let running = |pace| CaseState::Running {
        pid: "42".into(),
        strain: 0.0132,
        pace,
    };
    assert_eq!(
        running(pace).text(),
        "running now (process 42), at ε = 1.320 %, 770 steps/s, 1 h 02 min left"
    );
    std::fs::write(&file, r#"{"steps_per_s": 0.0}"#).unwrap();
    assert_eq!(pace_of(dir.path()), None);
    assert_eq!(
        running(None).text(),
        "running now (process 42), at ε = 1.320 %"
    );
}

fn cell(ty: usize, notch: bool, broken: bool, paper: f64) -> Compare {
    Compare {
        metric: Metric::Table10 { ty, notch, broken },
        paper: PaperValue::Number(paper),
        source: "Table 10".into(),
    }
}

#[test]
fn contact_counts_read_as_whole_numbers_and_percentages_keep_decimals() {
    let (_, g, d) = compare_cells(&cell(2, true, false, 2297.0), Some(4.0));
    assert_eq!(g, "4");
    assert_eq!(d, "**-99.8 %**");
    let (_, g, _) = compare_cells(&cell(2, false, false, 2317.0), Some(1205.0));
    assert_eq!(g, "1205");
    let pct = Compare {
        metric: Metric::NotchZoneDamageAtEndPct,
        paper: PaperValue::Number(22.5),
        source: String::new(),
    };
    assert_eq!(compare_cells(&pct, Some(6.0)).1, "6.000");
    // The same rule in the tables that show a metric without a paper
    // value (contact-area and damping sections).
    assert_eq!(Metric::Over075AtEnd.shown(4.0), "4");
    assert_eq!(Metric::PeakGross.shown(1.5), "1.500");
}

/// A run in progress counts as past its peak only once its last sample
/// is below the fraction of the highest one.
#[test]
fn past_peak_needs_the_stress_to_fall_below_the_fraction() {
    // Strain rising by 1 a sample, every sample damaged.
    let rows = |s: &[f64]| -> Vec<Row> {
        s.iter()
            .enumerate()
            .map(|(k, &x)| Row {
                stress_gross_pa: x,
                strain: k as f64,
                damage_all: 0.1,
                ..Row::default()
            })
            .collect()
    };
    assert!(!past_peak(&rows(&[]), 0.99));
    assert!(!past_peak(&rows(&[1.0, 2.0, 3.0]), 0.99), "still rising");
    assert!(
        !past_peak(&rows(&[1.0, 3.0, 2.98]), 0.99),
        "within 1 % of the peak"
    );
    assert!(past_peak(&rows(&[1.0, 3.0, 2.9]), 0.99));
    assert!(!past_peak(&rows(&[0.0, 0.0]), 0.99), "no load");
    let mut undamaged = rows(&[1.0, 3.0, 2.9]);
    undamaged.iter_mut().for_each(|r| r.damage_all = 0.0);
    assert!(!past_peak(&undamaged, 0.99), "a drop without damage");
    assert!(
        !past_peak(
            &rows(&[1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 3.0, 2.9]),
            0.99
        ),
        "within 1.2 × the peak's strain"
    );
    let seed1 = cases()
        .iter()
        .find(|c| c.id == "scatter_bilinear_seed1")
        .unwrap();
    assert_eq!(stop_fraction(seed1), Some(0.99));
}

#[test]
fn stress_at_interpolates_on_the_curve_and_not_beyond_it() {
    let rows = rows(&[(0.0, 0.0), (1.0, 10.0), (2.0, 5.0)]);
    assert_eq!(stress_at(&rows, 0.0), Some(0.0));
    assert_eq!(stress_at(&rows, 0.5), Some(5.0));
    assert_eq!(stress_at(&rows, 1.5), Some(7.5));
    assert_eq!(stress_at(&rows, 2.0), Some(5.0));
    assert_eq!(stress_at(&rows, 2.5), None);
    assert_eq!(stress_at(&rows, -1.0), None);
}

/// The faster-settings table gives the gap with and without the
/// start-up: a transient in the first samples shows in the whole-range
/// columns and not in the one beyond the start-up.
#[test]
fn the_faster_settings_table_leaves_the_start_up_out_of_its_last_gap() {
    let tmp = tempfile::tempdir().expect("temp dir");
    let root = tmp.path();
    let write = |case: &str, points: &[(f64, f64)]| {
        let dir = root.join(case);
        std::fs::create_dir_all(&dir).expect("dir");
        let mut csv = String::from("step,strain,stress_gross_pa\n");
        for (k, (e, s)) in points.iter().enumerate() {
            csv.push_str(&format!("{k},{e},{s}\n"));
        }
        std::fs::write(dir.join("stress_strain.csv"), csv).expect("csv");
    };
    // The reference rises to 10 Pa at ε = 1.0 and falls to 0 at 2.0.
    let reference: Vec<(f64, f64)> = (0..=20)
        .map(|k| (0.1 * k as f64, if k <= 10 { k } else { 20 - k } as f64))
        .collect();
    let mut faster = reference.clone();
    faster[1].1 += 0.5; // the start-up (ε = 0.1 < 0.25 × 1.0)
    faster[15].1 += 0.01; // past the peak
    write("case4_fast", &reference);
    write("case4_8dt", &faster);
    let mut md = String::new();
    fast_section(&mut md, root);
    let line = md
        .lines()
        .find(|l| l.starts_with("| `case4_8dt`"))
        .unwrap_or_else(|| panic!("no case4_8dt line in {md}"));
    assert!(
        line.contains("| 0–200.000 % | 5.00e-2 | 5.00e-2 | 1.00e-3 |"),
        "{line}"
    );
    assert!(md.contains("beyond the start-up"), "{md}");
}

/// Seed 1 of a scatter group is compared with the paper-settings run
/// only once that run has finished: while it is under way its summary
/// holds the highest stress so far, which is not a peak.
#[test]
fn the_scatter_check_waits_for_a_finished_reference() {
    let tmp = tempfile::tempdir().expect("temp dir");
    let root = tmp.path();
    let write = |case: &str, reason: &str, peak: f64, at: f64| {
        let dir = root.join(case);
        std::fs::create_dir_all(&dir).expect("dir");
        let summary = serde_json::json!({
            "end_reason": reason,
            "final_strain": 0.01,
            "peak_stress_pa": peak,
            "peak_stress_net_pa": 1.47 * peak,
            "strain_at_peak": at,
        });
        std::fs::write(dir.join("summary.json"), summary.to_string()).expect("summary");
    };
    let seed = "stress fell below 0.99 of the peak (2.2347 MPa) after the peak";
    write("scatter_bilinear_seed1", seed, 2.2347e6, 0.00489);
    write(
        "reduced_gk_bilinear",
        "interrupted by a signal at step 200000",
        1.2361e6,
        0.00075,
    );
    let mut md = String::new();
    scatter_section(&mut md, root);
    assert!(md.contains("(one seed)"), "{md}");
    assert!(md.contains("not yet (reduced_gk_bilinear"), "{md}");
    write(
        "reduced_gk_bilinear",
        "reached time.end_strain = 0.024",
        2.2e6,
        0.0049,
    );
    let mut md = String::new();
    scatter_section(&mut md, root);
    assert!(md.contains("peak +1.58 %"), "{md}");
}

/// The crack is the largest fall after the peak, not a larger wobble
/// before it, and is read with the broken counts on both sides.
#[test]
fn the_crack_is_the_largest_fall_after_the_peak() {
    let mut r = rows(&[
        (0.1, 1.0e6),
        (0.2, 0.2e6), // a fall before the peak: not the crack
        (0.3, 1.6e6),
        (0.4, 1.5e6),
        (0.5, 0.6e6),
        (0.6, 0.5e6),
    ]);
    for (k, row) in r.iter_mut().enumerate() {
        row.broken = 10 * k as u64;
    }
    assert_eq!(crack_through(&r), Some((0.5, 1.5e6, 0.6e6, 30, 40)));
    assert_eq!(crack_through(&r[..3]), None, "nothing after the peak");
    assert_eq!(crack_through(&[]), None);
}

/// The damping table appears once an α = 0.2 case has a curve, reads
/// each run at its own last sample, and gives an end count only for a
/// finished run (a run under way is marked as such, with no count).
#[test]
fn the_damping_table_gives_end_counts_of_finished_runs_only() {
    let tmp = tempfile::tempdir().expect("temp dir");
    let root = tmp.path();
    let write = |case: &str, over: u32, finished: bool| {
        let dir = root.join(case);
        std::fs::create_dir_all(&dir).expect("dir");
        let csv = format!(
            "step,strain,stress_gross_pa,damaged_over_075,damage_notch_zone\n\
             0,0.0,0.0,0,0.0\n1,0.005,2.2e6,0,0.04\n2,0.012,2.0e6,{over},0.14\n"
        );
        std::fs::write(dir.join("stress_strain.csv"), csv).expect("csv");
        if finished {
            let summary = serde_json::json!({
                "end_reason": "reached time.end_strain = 0.012",
                "final_strain": 0.012,
                "peak_stress_pa": 2.2e6,
                "peak_stress_net_pa": 3.3e6,
                "strain_at_peak": 0.005,
            });
            std::fs::write(dir.join("summary.json"), summary.to_string()).expect("summary");
        }
    };
    write("reduced_gk_bilinear_fast", 100, true);
    let mut md = String::new();
    damping_section(&mut md, root);
    assert!(md.is_empty(), "no α = 0.2 run yet: {md}");
    write("reduced_gk_bilinear_damping", 90, false);
    damping_section(&mut md, root);
    let row = |md: &str, what: &str| {
        md.lines()
            .find(|l| l.starts_with("| reduced mastic") && l.contains(what))
            .unwrap_or_else(|| panic!("no {what} row in {md}"))
            .to_string()
    };
    assert!(
        row(&md, "end strain").contains("| 1.200 | 1.200 (in progress, at ε = 1.200 %) |"),
        "{md}"
    );
    assert!(row(&md, "D > 0.75").contains("| 100 | — | 2655 |"), "{md}");
    write("reduced_gk_bilinear_damping", 90, true);
    let mut md = String::new();
    damping_section(&mut md, root);
    assert!(row(&md, "D > 0.75").contains("| 100 | 90 | 2655 |"), "{md}");
    assert!(
        row(&md, "notch-zone").contains("| 14.000 | 14.000 |"),
        "{md}"
    );
    assert!(
        !md.contains("mixture Case 4"),
        "Case 4 at α = 0.2 not run: {md}"
    );
}

#[test]
fn the_area_table_gives_an_end_count_only_for_the_pair_run_to_its_end() {
    let tmp = tempfile::tempdir().expect("temp dir");
    let root = tmp.path();
    let write = |case: &str, over: u32, peak: f64| {
        let dir = root.join(case);
        std::fs::create_dir_all(&dir).expect("dir");
        let csv = format!(
            "step,strain,stress_gross_pa,damaged_over_075,damage_notch_zone\n\
             0,0.0,0.0,0,0.0\n1,0.0025,{peak},0,0.04\n2,0.0147,{},{over},0.40\n",
            peak * 0.1
        );
        std::fs::write(dir.join("stress_strain.csv"), csv).expect("csv");
        let summary = serde_json::json!({
            "end_reason": "stress fell below 0.1 of the peak",
            "final_strain": 0.0147,
            "peak_stress_pa": peak,
            "peak_stress_net_pa": 1.47 * peak,
            "strain_at_peak": 0.0025,
        });
        std::fs::write(dir.join("summary.json"), summary.to_string()).expect("summary");
    };
    write("case4_16dt", 4041, 3.546e6);
    write("case1_face_peak", 12, 1.618e6);
    let mut md = String::new();
    area_section(&mut md, root);
    let rows = |md: &str, what: &str| -> Vec<String> {
        md.lines()
            .filter(|l| l.starts_with(what))
            .map(str::to_string)
            .collect()
    };
    let case4 = rows(&md, "| mixture Case 4");
    assert_eq!(case4.len(), 4, "{md}");
    assert!(case4[0].contains("| 3.546 | — | figure only |"), "{md}");
    assert!(
        case4[3].contains("D > 0.75 at the end | 4041 | — | 4876 |"),
        "{md}"
    );
    // A pair run to the peak has no end count: its end is a peak stop.
    let case1 = rows(&md, "| mixture Case 1");
    assert_eq!(case1.len(), 3, "{md}");
    assert!(!case1.iter().any(|r| r.contains("D > 0.75")), "{md}");
    write("case4_sphere_area", 4500, 5.1e6);
    let mut md = String::new();
    area_section(&mut md, root);
    assert!(
        rows(&md, "| mixture Case 4")[3].contains("| 4041 | 4500 | 4876 |"),
        "{md}"
    );
}

/// A case that stops at its peak (the stress 20 % or 1 % below it)
/// compares nothing of the test's end: an end-of-test comparison in
/// such a case would read a run that never got there.
#[test]
fn the_to_the_peak_comparisons_are_peak_comparisons() {
    let to_the_peak = |c: &Case| {
        c.set.iter().any(|s| {
            s == "time.stop_below_peak_fraction=0.8" || s == "time.stop_below_peak_fraction=0.99"
        })
    };
    let mut n = 0;
    for list in cases()
        .iter()
        .filter(|c| to_the_peak(c))
        .filter_map(|c| match &c.kind {
            Kind::Specimen(l) => Some(l),
            Kind::Study(_) => None,
        })
    {
        n += 1;
        for c in list {
            assert!(
                matches!(
                    c.metric,
                    Metric::PeakGross
                        | Metric::PeakNet
                        | Metric::StrainAtPeak
                        | Metric::Over075AtPeakPct
                        | Metric::PeakAgainst(_)
                ),
                "{}",
                c.source
            );
        }
    }
    assert!(n > 5, "{n} cases run to their peak");
}

#[test]
fn a_run_without_a_summary_has_the_sampled_curves_peak_and_nothing_else() {
    let rows = rows(&[(0.001, 1.0e6), (0.002, 3.0e6), (0.003, 2.0e6)]);
    assert_eq!(sampled_peak(&Metric::PeakGross, &rows), Some(3.0));
    assert_eq!(sampled_peak(&Metric::PeakNet, &rows), Some(4.5));
    let at = sampled_peak(&Metric::StrainAtPeak, &rows).expect("strain");
    assert!((at - 0.2).abs() < 1e-12, "{at}");
    assert_eq!(sampled_peak(&Metric::BrokenAtEnd, &rows), None);
    assert_eq!(sampled_peak(&Metric::PeakGross, &[]), None);
}

fn curve(points: &[(f64, f64)]) -> Vec<Sample> {
    points
        .iter()
        .map(|&(strain, stress_pa)| Sample {
            time_s: 0.0,
            strain,
            stress_pa,
            damage: 0.0,
        })
        .collect()
}

#[test]
fn relations_judge_sequences() {
    assert!(Relation::Rises.holds(&[1.0, 2.0, 3.0]));
    assert!(!Relation::Rises.holds(&[1.0, 3.0, 2.0]));
    assert!(Relation::Falls.holds(&[3.0, 2.0]));
    assert!(Relation::SameAsFirst(0.1).holds(&[1.0, 1.05, 0.95]));
    assert!(!Relation::SameAsFirst(0.1).holds(&[1.0, 1.2]));
    assert!(Relation::NotAboveFirst.holds(&[2.0, 1.0, 2.0]));
    assert!(!Relation::NotAboveFirst.holds(&[2.0, 2.1]));
    assert!(Relation::Equals(vec![1e6, 2e6]).holds(&[1.0000005e6, 1.9999e6]));
    assert!(!Relation::Equals(vec![1e6, 2e6]).holds(&[1e6]));
    assert!(Relation::Below(2e6).holds(&[1.9e6]));
    assert!(!Relation::Below(2e6).holds(&[2e6]));
    assert!(!Relation::Rises.holds(&[]), "no variants is not a trend");
    assert!(!Relation::Rises.holds(&[1.0, f64::NAN]));
}

#[test]
fn softening_runs_from_the_peak_to_half_of_it() {
    use super::sweep::softening_strain;
    let c = curve(&[(0.0, 0.0), (1.0, 10.0), (2.0, 8.0), (3.0, 4.0), (4.0, 0.0)]);
    assert_eq!(softening_strain(&c), 2.0);
    // Never below half: to the end.
    let c = curve(&[(0.0, 0.0), (1.0, 10.0), (5.0, 6.0)]);
    assert_eq!(softening_strain(&c), 4.0);
    assert!(softening_strain(&[]).is_nan());
}

#[test]
fn selection_by_id_group_and_all() {
    let ids = |v: Vec<&Case>| v.iter().map(|c| c.id.clone()).collect::<Vec<_>>();
    assert_eq!(ids(select(&["fig07".into()]).unwrap()), ["fig07"]);
    let tp = ids(select(&["two_particle".into()]).unwrap());
    assert_eq!(tp.len(), 7);
    // In the order given, each once.
    let both = ids(select(&["fig07".into(), "two_particle".into()]).unwrap());
    assert_eq!(both[0], "fig07");
    assert_eq!(both.len(), 7);
    let mut sorted = both.clone();
    sorted.sort();
    let mut tp_sorted = tp.clone();
    tp_sorted.sort();
    assert_eq!(sorted, tp_sorted);
    let two = ids(select(&["case1".into(), "fig06".into()]).unwrap());
    assert_eq!(two, ["case1", "fig06"]);
    assert_eq!(select(&["all".into()]).unwrap().len(), cases().len());
    let e = select(&["fig99".into()]).unwrap_err();
    assert_eq!(e.exit_code(), 2);
    assert!(e.to_string().contains("fig99") && e.to_string().contains("reduced_gk_brittle"));
}

#[test]
fn case_ids_are_unique_and_folder_safe() {
    let mut ids: Vec<&str> = cases().iter().map(|c| c.id.as_str()).collect();
    ids.sort();
    ids.dedup();
    assert_eq!(ids.len(), cases().len());
    for c in cases() {
        assert!(c
            .id
            .chars()
            .all(|ch| ch.is_ascii_lowercase() || ch.is_ascii_digit() || ch == '_'));
        // A group name never shadows a case id.
        assert!(!cases().iter().any(|o| o.id == c.group), "{}", c.group);
    }
}

#[test]
fn containment_allows_filled_defaults_only() {
    let want: toml::Value = toml::from_str("a = 1\n[b]\nc = \"x\"\n").unwrap();
    let more: toml::Value = toml::from_str("a = 1\nz = 2\n[b]\nc = \"x\"\nd = 3\n").unwrap();
    let other: toml::Value = toml::from_str("a = 2\n[b]\nc = \"x\"\n").unwrap();
    assert!(contained(&want, &more));
    assert!(!contained(&want, &other));
    assert!(!contained(&more, &want));
}

#[test]
fn relative_paths_between_report_and_images() {
    assert_eq!(
        rel(Path::new("docs"), Path::new("docs/results/x/a.png")),
        "results/x/a.png"
    );
    assert_eq!(
        rel(Path::new("out/r"), Path::new("out/img/a.png")),
        "../img/a.png"
    );
}
