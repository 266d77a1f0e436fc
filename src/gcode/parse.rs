//! One block (line) of words into its codes and values: the N number first, at most one word
//! per letter except G and M, at most one G code per modal group and one M code per group, and
//! the refusals of words and codes outside the subset.

use super::GcodeError;
use super::lex::Word;

/// A G or M code in tenths (G61.1 = 611, G1 = 10).
pub type Code = u16;

/// A code and the column of its word.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CodeAt {
    /// Tenths.
    pub code: Code,
    /// Column of the G or M.
    pub column: usize,
}

/// A value and the column of its word.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ValueAt {
    /// The number.
    pub value: f64,
    /// Column of the letter.
    pub column: usize,
}

/// G modal groups of the subset (LinuxCNC's numbering).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Group {
    /// 0: non-modal (G4).
    NonModal = 0,
    /// 1: motion (G0 G1 G2 G3 G80).
    Motion = 1,
    /// 2: plane (G17 G18 G19).
    Plane = 2,
    /// 3: distance (G90 G91).
    Distance = 3,
    /// 4: arc distance (G90.1 G91.1).
    ArcDistance = 4,
    /// 5: feed mode (G94).
    FeedMode = 5,
    /// 6: units (G20 G21).
    Units = 6,
    /// 7: cutter compensation (G40).
    CutterComp = 7,
    /// 8: tool length (G43 G49).
    ToolLength = 8,
    /// 10: canned-cycle return (G98 G99).
    Return = 10,
    /// 12: coordinate system (G54).
    CoordSystem = 12,
    /// 13: path control (G61 G61.1 G64).
    PathControl = 13,
    /// 14: spindle speed mode (G97).
    SpindleMode = 14,
}

impl Group {
    fn name(self) -> &'static str {
        match self {
            Self::NonModal => "0 (non-modal)",
            Self::Motion => "1 (motion)",
            Self::Plane => "2 (plane)",
            Self::Distance => "3 (distance mode)",
            Self::ArcDistance => "4 (arc distance mode)",
            Self::FeedMode => "5 (feed rate mode)",
            Self::Units => "6 (units)",
            Self::CutterComp => "7 (cutter compensation)",
            Self::ToolLength => "8 (tool length offset)",
            Self::Return => "10 (canned cycle return)",
            Self::CoordSystem => "12 (coordinate system)",
            Self::PathControl => "13 (path control)",
            Self::SpindleMode => "14 (spindle speed mode)",
        }
    }
}

/// `G61.1`, `M3`: the code's name.
pub fn code_name(letter: char, code: Code) -> String {
    if code.is_multiple_of(10) {
        format!("{letter}{}", code / 10)
    } else {
        format!("{letter}{}.{}", code / 10, code % 10)
    }
}

/// The group of an accepted G code, or why it is refused.
fn g_group(code: Code) -> Result<Group, String> {
    let name = code_name('G', code);
    Ok(match code {
        40 => Group::NonModal,
        0 | 10 | 20 | 30 | 800 => Group::Motion,
        170 | 180 | 190 => Group::Plane,
        900 | 910 => Group::Distance,
        901 | 911 => Group::ArcDistance,
        940 => Group::FeedMode,
        200 | 210 => Group::Units,
        400 => Group::CutterComp,
        430 | 490 => Group::ToolLength,
        980 | 990 => Group::Return,
        540 => Group::CoordSystem,
        610 | 611 | 640 => Group::PathControl,
        970 => Group::SpindleMode,
        280 | 281 | 300 | 301 => {
            return Err(format!(
                "{name} is not supported (needs a machine home; post with safe retracts to clearance height)"
            ));
        }
        530 => {
            return Err(format!(
                "{name} is not supported (machine coordinates; post with safe retracts to clearance height)"
            ));
        }
        410 | 411 | 420 | 421 => {
            return Err(format!(
                "cutter radius compensation ({name}) is not supported: post with compensation in computer"
            ));
        }
        730 | 740 | 760 | 810..=890 => {
            return Err(format!("canned cycle {name} is not supported: expand the cycles in the CAM"));
        }
        930 => return Err(format!("inverse-time feed ({name}) is not supported: post with G94 feeds")),
        950 => return Err(format!("feed per revolution ({name}) is not supported: post with G94 feeds")),
        960 => return Err(format!("constant surface speed ({name}) is not supported")),
        550..=593 => {
            return Err(format!(
                "work offset {name} is not supported: only G54, placed by gcode_options.work_origin"
            ));
        }
        171 | 181 | 191 => return Err(format!("the UVW plane ({name}) is not supported")),
        50..=53 => return Err(format!("splines ({name}) are not supported")),
        70 | 80 => return Err(format!("lathe diameter mode ({name}) is not supported")),
        330..=339 => return Err(format!("spindle-synchronised motion ({name}) is not supported")),
        380..=389 => return Err(format!("probing ({name}) is not supported")),
        100 => return Err(format!("{name} (setting offsets and tool data) is not supported")),
        431 | 432 => return Err(format!("dynamic tool length offset ({name}) is not supported")),
        520 | 920..=923 => return Err(format!("coordinate offsets ({name}) are not supported")),
        680 | 690 => return Err(format!("coordinate rotation ({name}) is not supported")),
        _ => return Err(format!("{name} is not supported")),
    })
}

/// M groups of the subset (LinuxCNC's numbering): 4 stop, 6 tool change, 7 spindle, 8 coolant.
fn m_group(code: Code) -> Result<u8, String> {
    Ok(match code {
        0 | 10 | 20 | 300 => 4,
        60 => 6,
        30 | 40 | 50 => 7,
        70 | 80 | 90 => 8,
        _ => return Err(format!("{} is not supported", code_name('M', code))),
    })
}

/// The words of one block, sorted by kind.
#[derive(Debug, Clone, Default)]
pub struct Block {
    /// The N number.
    pub n: Option<f64>,
    /// G codes with their group.
    pub g: Vec<(CodeAt, Group)>,
    /// M codes.
    pub m: Vec<CodeAt>,
    /// Every other letter's value, by `letter - b'A'`.
    pub values: [Option<ValueAt>; 26],
}

impl Block {
    /// The value of `letter`.
    #[inline]
    pub fn get(&self, letter: u8) -> Option<ValueAt> {
        self.values[(letter - b'A') as usize]
    }

    /// The G code of `group` on this block.
    pub fn g_of(&self, group: Group) -> Option<CodeAt> {
        self.g.iter().find(|(_, g)| *g == group).map(|(c, _)| *c)
    }

    /// Whether the block holds G code `code`.
    pub fn has_g(&self, code: Code) -> Option<CodeAt> {
        self.g.iter().find(|(c, _)| c.code == code).map(|(c, _)| *c)
    }

    /// Whether the block holds M code `code`.
    pub fn has_m(&self, code: Code) -> Option<CodeAt> {
        self.m.iter().find(|c| c.code == code).copied()
    }

    /// Empties the block for reuse.
    fn clear(&mut self) {
        self.n = None;
        self.g.clear();
        self.m.clear();
        self.values = [None; 26];
    }
}

fn err(line: usize, column: usize, message: impl Into<String>) -> GcodeError {
    GcodeError { line, column, message: message.into(), too_large: false }
}

/// A G or M number in tenths: within 1e-4 of an integer or a tenth, >= 0.
fn tenths(line: usize, w: &Word) -> Result<Code, GcodeError> {
    let l = w.letter as char;
    let t = (w.value * 10.0).round();
    if !(w.value >= 0.0) || (w.value - t / 10.0).abs() > 1e-4 || t > f64::from(u16::MAX) {
        return Err(err(line, w.column, format!("{l}{} is not a valid {l} code", w.value)));
    }
    Ok(t as Code)
}

/// Sorts the words of line `line` into `block`, with the block-level checks.
pub fn parse(line: usize, words: &[Word], block: &mut Block) -> Result<(), GcodeError> {
    block.clear();
    for (i, w) in words.iter().enumerate() {
        let l = w.letter as char;
        match w.letter {
            b'N' => {
                if i != 0 {
                    return Err(err(line, w.column, "the N word must be the first word of the line"));
                }
                if !(w.value >= 0.0) {
                    return Err(err(line, w.column, format!("N{} is not a line number", w.value)));
                }
                block.n = Some(w.value);
            }
            b'G' => {
                let code = tenths(line, w)?;
                let group = g_group(code).map_err(|m| err(line, w.column, m))?;
                if let Some((other, _)) = block.g.iter().find(|(_, g)| *g == group) {
                    return Err(err(
                        line,
                        w.column,
                        format!(
                            "{} and {} are both in modal group {}: at most one per line",
                            code_name('G', other.code),
                            code_name('G', code),
                            group.name()
                        ),
                    ));
                }
                block.g.push((CodeAt { code, column: w.column }, group));
            }
            b'M' => {
                let code = tenths(line, w)?;
                let group = m_group(code).map_err(|m| err(line, w.column, m))?;
                if let Some(other) = block.m.iter().find(|c| m_group(c.code) == Ok(group)) {
                    return Err(err(
                        line,
                        w.column,
                        format!(
                            "{} and {} are in the same modal group: at most one per line",
                            code_name('M', other.code),
                            code_name('M', code)
                        ),
                    ));
                }
                block.m.push(CodeAt { code, column: w.column });
            }
            b'A' | b'B' | b'C' | b'F' | b'H' | b'I' | b'J' | b'K' | b'O' | b'P' | b'Q' | b'R' | b'S'
            | b'T' | b'X' | b'Y' | b'Z' => {
                let slot = &mut block.values[(w.letter - b'A') as usize];
                if slot.is_some() {
                    return Err(err(line, w.column, format!("two {l} words on one line")));
                }
                *slot = Some(ValueAt { value: w.value, column: w.column });
            }
            b'U' | b'V' | b'W' => {
                return Err(err(
                    line,
                    w.column,
                    format!("{l} words are not supported (the axes are X Y Z A B C)"),
                ));
            }
            b'E' => {
                return Err(err(
                    line,
                    w.column,
                    "E words are not supported (G-code numbers have no exponent: write 100, not 1e2)",
                ));
            }
            b'D' => {
                return Err(err(line, w.column, "D words (cutter compensation) are not supported"));
            }
            b'L' => {
                return Err(err(line, w.column, "L words (G10, canned cycles) are not supported"));
            }
            _ => return Err(err(line, w.column, format!("{l} words are not supported"))),
        }
    }
    if let Some(h) = block.get(b'H')
        && block.has_g(430).is_none()
    {
        return Err(err(line, h.column, "an H word without G43 is not supported"));
    }
    Ok(())
}
