//! Table III: successful rolling tasks I–IV out of the replicates, next to the paper's.

/// The paper's Table III (10 replicates): successes of rolling I, II, III, IV.
pub const PAPER_TABLE_III: [u32; 4] = [10, 10, 8, 6];

/// Successes per rolling task: a task counts when it and every task before it succeeded
/// (the tasks run in succession; a trial that fails stops rolling).
pub fn successes(trials: &[Vec<bool>], tasks: usize) -> Vec<u32> {
    (0..tasks)
        .map(|k| {
            trials
                .iter()
                .filter(|t| t.len() > k && t[..=k].iter().all(|s| *s))
                .count() as u32
        })
        .collect()
}

/// The Markdown table of one condition.
pub fn table_iii(condition: &str, trials: &[Vec<bool>], tasks: usize) -> String {
    let ours = successes(trials, tasks);
    let roman = ["I", "II", "III", "IV", "V", "VI", "VII", "VIII"];
    let head: Vec<&str> = (0..tasks)
        .map(|k| roman.get(k).copied().unwrap_or("…"))
        .collect();
    let mut s = format!(
        "| rolling order ({condition}) | {} |\n|---|{}\n",
        head.join(" | "),
        "---|".repeat(tasks)
    );
    s.push_str(&format!(
        "| handsync ({} replicates) | {} |\n",
        trials.len(),
        ours.iter()
            .map(|v| v.to_string())
            .collect::<Vec<_>>()
            .join(" | ")
    ));
    if tasks == 4 {
        s.push_str(&format!(
            "| paper (10 replicates) | {} |\n",
            PAPER_TABLE_III.map(|v| v.to_string()).join(" | ")
        ));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_task_counts_only_after_every_earlier_one() {
        let trials = vec![
            vec![true, true, true, true],
            vec![true, false, true, true],
            vec![true, true],
        ];
        assert_eq!(successes(&trials, 4), vec![3, 2, 1, 1]);
        let t = table_iii("unperturbed", &trials, 4);
        assert!(
            t.contains("| handsync (3 replicates) | 3 | 2 | 1 | 1 |"),
            "{t}"
        );
        assert!(t.contains("| paper (10 replicates) | 10 | 10 | 8 | 6 |"));
    }
}
