//! The four fingers of the Allegro hand, in the model's joint order.

/// One finger. Order (and joint/actuator order in the MJCF): first/index `ff`, middle `mf`,
/// ring `rf`, thumb `th`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Finger {
    /// The index (first) finger, `ff`.
    Index,
    /// The middle finger, `mf`.
    Middle,
    /// The ring finger, `rf`.
    Ring,
    /// The thumb, `th`.
    Thumb,
}

impl Finger {
    /// All fingers in model order.
    pub const ALL: [Finger; 4] = [Finger::Index, Finger::Middle, Finger::Ring, Finger::Thumb];

    /// Position in [`Finger::ALL`] (0..4); joint `j` of this finger is hand joint `4 * index + j`.
    pub const fn index(self) -> usize {
        match self {
            Finger::Index => 0,
            Finger::Middle => 1,
            Finger::Ring => 2,
            Finger::Thumb => 3,
        }
    }

    /// Inverse of [`Finger::index`].
    pub const fn from_index(i: usize) -> Option<Finger> {
        match i {
            0 => Some(Finger::Index),
            1 => Some(Finger::Middle),
            2 => Some(Finger::Ring),
            3 => Some(Finger::Thumb),
            _ => None,
        }
    }

    /// The finger's name as the bus keys and plan messages spell it: `index`, `middle`, `ring`,
    /// `thumb`.
    pub const fn name(self) -> &'static str {
        match self {
            Finger::Index => "index",
            Finger::Middle => "middle",
            Finger::Ring => "ring",
            Finger::Thumb => "thumb",
        }
    }

    /// The MJCF name prefix: `ff`, `mf`, `rf`, `th`.
    pub const fn prefix(self) -> &'static str {
        match self {
            Finger::Index => "ff",
            Finger::Middle => "mf",
            Finger::Ring => "rf",
            Finger::Thumb => "th",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn index_round_trips() {
        for (i, f) in Finger::ALL.iter().enumerate() {
            assert_eq!(f.index(), i);
            assert_eq!(Finger::from_index(i), Some(*f));
        }
        assert_eq!(Finger::from_index(4), None);
    }
}
