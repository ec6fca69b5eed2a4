//! The abstract syntax tree of a `.mission` file.
//!
//! Every node carries a [`Span`]; spans are ignored by `PartialEq` (Cedar's
//! `Node<T>`), so tests compare structure. Formula trees are at most
//! [`MAX_FORMULA_DEPTH`](missionc_diagnostics::limits::MAX_FORMULA_DEPTH)
//! deep (the parser cuts deeper ones), and chains of `&&`/`||` are flat, so
//! recursive walks, printing and `Drop` cannot overflow the stack.

use missionc_diagnostics::Span;
use serde::Serialize;

/// A value with the span it was parsed from. Serialises as the bare value.
#[derive(Clone, Debug)]
pub struct Node<T> {
    /// The value.
    pub node: T,
    /// Where it was written.
    pub span: Span,
}

impl<T: Serialize> Serialize for Node<T> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        self.node.serialize(s)
    }
}

impl<T> Node<T> {
    /// A node over `[start, end)`.
    pub fn new(node: T, start: usize, end: usize) -> Node<T> {
        Node {
            node,
            span: Span::new(start, end),
        }
    }
}

impl<T: PartialEq> PartialEq for Node<T> {
    fn eq(&self, other: &Self) -> bool {
        self.node == other.node
    }
}

/// A name as written.
pub type Ident = Node<String>;

/// A number as written (`inf` is `f64::INFINITY`).
pub type Num = Node<f64>;

/// A whole file: its items in order.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Mission {
    /// The items.
    pub items: Vec<Node<Item>>,
}

/// A top-level item.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "item", rename_all = "snake_case")]
pub enum Item {
    /// `mission NAME;`
    Mission {
        /// The mission's name.
        name: Ident,
    },
    /// `region NAME = box [..] .. [..] label L, …;`
    Region(Region),
    /// `grid NAME = box [..] .. [..] divide [..] label L, …;`
    Grid(Grid),
    /// `label NAME = R, …;`
    Label {
        /// The label.
        name: Ident,
        /// The regions it holds in.
        regions: Vec<Ident>,
    },
    /// `transition A -> B : d;` or `A <-> B`.
    Transition {
        /// Source region.
        from: Ident,
        /// Target region.
        to: Ident,
        /// `<->`: both directions.
        both_ways: bool,
        /// Duration.
        duration: Num,
    },
    /// `adjacency auto;` or `adjacency explicit;`
    Adjacency {
        /// Whether automatic transitions are added.
        auto: bool,
    },
    /// `overapprox FACTOR;`
    Overapprox {
        /// The factor.
        factor: Num,
    },
    /// `dynamics NAME { … }`
    Dynamics(Block),
    /// `agent NAME { … }`
    Agent(Block),
    /// `operator AGENT { … }`
    Operator(Block),
    /// `map NAME { file = "…"; … }`: a grid of regions read from a ROS
    /// `map_server` map.
    Map(Block),
    /// `simulation { … }`
    Simulation(Block),
    /// An item that did not parse (already reported).
    Error,
}

/// A box region.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Region {
    /// Its name.
    pub name: Ident,
    /// Minimum corner.
    pub min: Node<Vec<Num>>,
    /// Maximum corner.
    pub max: Node<Vec<Num>>,
    /// Inline labels.
    pub labels: Vec<Ident>,
}

/// A box divided into a grid of regions `NAME_i_j…`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Grid {
    /// The cells' name prefix.
    pub name: Ident,
    /// Minimum corner.
    pub min: Node<Vec<Num>>,
    /// Maximum corner.
    pub max: Node<Vec<Num>>,
    /// Cells per axis.
    pub divide: Node<Vec<Num>>,
    /// Labels of every cell.
    pub labels: Vec<Ident>,
}

/// A `{ … }` block of fields, with the item's name where it has one.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Block {
    /// The item's name (`None` for `simulation`).
    pub name: Option<Ident>,
    /// The fields in order.
    pub fields: Vec<Node<Field>>,
}

/// `name = value;`, `name value;`, `name: formula;` or `name { … }`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Field {
    /// The field's name.
    pub name: Ident,
    /// Its value.
    pub value: FieldValue,
}

/// The value part of a field.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FieldValue {
    /// `= value`
    Assign(Node<Value>),
    /// a value without `=` (`start r1;`, `script "f.csv";`)
    Bare(Node<Value>),
    /// `: formula`
    Formula(Formula),
    /// `{ fields }`
    Block(Vec<Node<Field>>),
    /// A field that did not parse (already reported).
    Error,
}

/// A field value.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Value {
    /// A number.
    Number(f64),
    /// A name.
    Name(String),
    /// A string, escapes resolved.
    Str(String),
    /// `[v, …]` (matrices are lists of rows).
    List(Vec<Node<Value>>),
    /// `name(v, …)`, as in `beta(2, 2)`.
    Call {
        /// The function.
        name: Ident,
        /// Its arguments.
        args: Vec<Node<Value>>,
    },
    /// A value that did not parse (already reported).
    Error,
}

/// A formula node. Serialises as its kind.
#[derive(Clone, Debug)]
pub struct Formula {
    /// What it is.
    pub kind: FormulaKind,
    /// The whole formula.
    pub span: Span,
    /// The operator token (the whole span for atoms).
    pub op: Span,
    /// Height of the tree (an atom is 1).
    pub depth: u32,
}

impl Serialize for Formula {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        self.kind.serialize(s)
    }
}

impl PartialEq for Formula {
    fn eq(&self, other: &Self) -> bool {
        self.kind == other.kind
    }
}

/// The formula constructors of LANGUAGE.md.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "op", rename_all = "snake_case")]
pub enum FormulaKind {
    /// `true`
    True,
    /// `false`
    False,
    /// A region or label.
    Prop {
        /// Its name.
        name: String,
    },
    /// `!f`
    Not {
        /// Operand.
        f: Box<Formula>,
    },
    /// `f && g && …` (flat)
    And {
        /// Operands.
        fs: Vec<Formula>,
    },
    /// `f || g || …` (flat)
    Or {
        /// Operands.
        fs: Vec<Formula>,
    },
    /// `f -> g`
    Implies {
        /// Premise.
        lhs: Box<Formula>,
        /// Conclusion.
        rhs: Box<Formula>,
    },
    /// `F I f`
    Eventually {
        /// Interval (absent: `[0, inf]`).
        interval: Option<Node<Interval>>,
        /// Operand.
        f: Box<Formula>,
    },
    /// `G I f`
    Always {
        /// Interval (absent: `[0, inf]`).
        interval: Option<Node<Interval>>,
        /// Operand.
        f: Box<Formula>,
    },
    /// `f U I g`
    Until {
        /// Interval (absent: `[0, inf]`).
        interval: Option<Node<Interval>>,
        /// Left operand.
        lhs: Box<Formula>,
        /// Right operand.
        rhs: Box<Formula>,
    },
    /// A formula that did not parse or was cut for depth (already reported).
    Error,
}

/// `[a, b]`, `[a, inf]` or `<= b`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Interval {
    /// Lower end (`0` for `<= b`).
    pub lower: Num,
    /// Upper end (`f64::INFINITY` for `inf`).
    pub upper: Num,
    /// Written as `<= b`.
    pub le: bool,
}

/// Moving a subtree's spans, for splicing a re-parsed item into a tree
/// (the language server re-parses only the items an edit touches).
pub trait Shift {
    /// Adds `by` to every span (offsets stay non-negative: the caller moves
    /// nodes that lie after an edit by the edit's growth).
    fn shift(&mut self, by: isize);
}

fn moved(s: &mut Span, by: isize) {
    let m = |x: usize| x.saturating_add_signed(by);
    *s = Span::new(m(s.start), m(s.end));
}

impl<T: Shift> Shift for Node<T> {
    fn shift(&mut self, by: isize) {
        moved(&mut self.span, by);
        self.node.shift(by);
    }
}

impl<T: Shift> Shift for Vec<T> {
    fn shift(&mut self, by: isize) {
        for x in self {
            x.shift(by);
        }
    }
}

impl<T: Shift> Shift for Option<T> {
    fn shift(&mut self, by: isize) {
        if let Some(x) = self {
            x.shift(by);
        }
    }
}

impl<T: Shift> Shift for Box<T> {
    fn shift(&mut self, by: isize) {
        (**self).shift(by);
    }
}

impl Shift for String {
    fn shift(&mut self, _: isize) {}
}

impl Shift for f64 {
    fn shift(&mut self, _: isize) {}
}

impl Shift for Item {
    fn shift(&mut self, by: isize) {
        match self {
            Item::Mission { name } => name.shift(by),
            Item::Region(r) => r.shift(by),
            Item::Grid(g) => {
                g.name.shift(by);
                g.min.shift(by);
                g.max.shift(by);
                g.divide.shift(by);
                g.labels.shift(by);
            }
            Item::Label { name, regions } => {
                name.shift(by);
                regions.shift(by);
            }
            Item::Transition {
                from, to, duration, ..
            } => {
                from.shift(by);
                to.shift(by);
                duration.shift(by);
            }
            Item::Adjacency { .. } | Item::Error => {}
            Item::Overapprox { factor } => factor.shift(by),
            Item::Dynamics(b)
            | Item::Agent(b)
            | Item::Operator(b)
            | Item::Map(b)
            | Item::Simulation(b) => b.shift(by),
        }
    }
}

impl Shift for Region {
    fn shift(&mut self, by: isize) {
        self.name.shift(by);
        self.min.shift(by);
        self.max.shift(by);
        self.labels.shift(by);
    }
}

impl Shift for Block {
    fn shift(&mut self, by: isize) {
        self.name.shift(by);
        self.fields.shift(by);
    }
}

impl Shift for Field {
    fn shift(&mut self, by: isize) {
        self.name.shift(by);
        match &mut self.value {
            FieldValue::Assign(v) | FieldValue::Bare(v) => v.shift(by),
            FieldValue::Formula(f) => f.shift(by),
            FieldValue::Block(fields) => fields.shift(by),
            FieldValue::Error => {}
        }
    }
}

impl Shift for Value {
    fn shift(&mut self, by: isize) {
        match self {
            Value::List(vs) => vs.shift(by),
            Value::Call { name, args } => {
                name.shift(by);
                args.shift(by);
            }
            Value::Number(_) | Value::Name(_) | Value::Str(_) | Value::Error => {}
        }
    }
}

impl Shift for Interval {
    fn shift(&mut self, by: isize) {
        self.lower.shift(by);
        self.upper.shift(by);
    }
}

impl Shift for Formula {
    fn shift(&mut self, by: isize) {
        moved(&mut self.span, by);
        moved(&mut self.op, by);
        match &mut self.kind {
            FormulaKind::Not { f } => f.shift(by),
            FormulaKind::And { fs } | FormulaKind::Or { fs } => fs.shift(by),
            FormulaKind::Implies { lhs, rhs } => {
                lhs.shift(by);
                rhs.shift(by);
            }
            FormulaKind::Eventually { interval, f } | FormulaKind::Always { interval, f } => {
                interval.shift(by);
                f.shift(by);
            }
            FormulaKind::Until { interval, lhs, rhs } => {
                interval.shift(by);
                lhs.shift(by);
                rhs.shift(by);
            }
            FormulaKind::True
            | FormulaKind::False
            | FormulaKind::Prop { .. }
            | FormulaKind::Error => {}
        }
    }
}
