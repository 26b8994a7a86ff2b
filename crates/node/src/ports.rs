//! Typed ports: what a node declares ([`Ports`], [`PortSpec`]) and the macros that declare a
//! node's ports once and read and write them through typed fields ([`inputs!`](crate::inputs),
//! [`outputs!`](crate::outputs)).
//!
//! A port's name is written in one place, the field of the inputs or outputs struct; the node
//! declares its ports from those structs, reads its inputs into one and sets its outputs from
//! the other. A misspelt port is an unknown field (a compile error, not a failed lookup at run
//! time), and an output left out is a missing field.

use crate::Value;
use relievo_value::ValueType;

/// A typed port of a node kind.
#[derive(Clone, Debug)]
pub struct PortSpec {
    /// Port name.
    pub name: &'static str,
    /// Value type carried.
    pub ty: ValueType,
    /// What it is.
    pub doc: &'static str,
    /// For inputs: may be left unconnected.
    pub optional: bool,
}

/// The ports a node kind declares, built in [`crate::Node::ports`].
#[derive(Default, Debug)]
pub struct Ports {
    pub(crate) inputs: Vec<PortSpec>,
    pub(crate) outputs: Vec<PortSpec>,
}

impl Ports {
    fn push(
        list: &mut Vec<PortSpec>,
        name: &'static str,
        ty: ValueType,
        doc: &'static str,
        optional: bool,
    ) {
        // Doc comments arrive through the macros with their leading space.
        list.push(PortSpec {
            name,
            ty,
            doc: doc.trim(),
            optional,
        });
    }
    /// A required input carrying `T`.
    pub fn input<T: Value>(&mut self, name: &'static str, doc: &'static str) -> &mut Self {
        Self::push(&mut self.inputs, name, ValueType::of::<T>(), doc, false);
        self
    }
    /// An optional input carrying `T`.
    pub fn optional_input<T: Value>(&mut self, name: &'static str, doc: &'static str) -> &mut Self {
        Self::push(&mut self.inputs, name, ValueType::of::<T>(), doc, true);
        self
    }
    /// An output carrying `T`.
    pub fn output<T: Value>(&mut self, name: &'static str, doc: &'static str) -> &mut Self {
        Self::push(&mut self.outputs, name, ValueType::of::<T>(), doc, false);
        self
    }
}

/// Declares a node's inputs once: a struct with one field per port (`&T`, or `Option<&T>` for
/// an input that may be left unconnected), in port order, each field's doc comment the port's
/// doc. It gets `declare(&mut Ports)` (for [`crate::Node::ports`]) and `read(&Io)`, which
/// takes every input (errors convert with `?`).
///
/// ```
/// use relievo_node::{Io, Node, NodeError, NoParams, Ports};
///
/// relievo_node::inputs! {
///     /// The inputs of `demo.add`.
///     pub struct AddIn {
///         /// the first number
///         a: f64,
///         /// added when connected
///         b: Option<f64>,
///     }
/// }
/// relievo_node::outputs! {
///     /// The outputs of `demo.add`.
///     pub struct AddOut {
///         /// a + b
///         sum: f64,
///     }
/// }
///
/// pub struct Add;
/// impl Node for Add {
///     const KIND: &'static str = "demo.add";
///     const VERSION: u32 = 1;
///     const DOC: &'static str = "Adds two numbers.";
///     type Params = NoParams;
///     fn ports(p: &mut Ports) {
///         AddIn::declare(p);
///         AddOut::declare(p);
///     }
///     fn run(_: &NoParams, io: &mut Io<'_>) -> Result<(), NodeError> {
///         let i = AddIn::read(io)?;
///         AddOut { sum: i.a + i.b.copied().unwrap_or(0.0) }.write(io);
///         Ok(())
///     }
/// }
/// # let mut r = relievo_node::Registry::new();
/// # r.add::<Add>();
/// # assert!(r.get("demo.add").unwrap().input("b").unwrap().optional);
/// ```
#[macro_export]
macro_rules! inputs {
    ($(#[$meta:meta])* $vis:vis struct $name:ident { $($body:tt)* }) => {
        $crate::__inputs! {
            @ [$(#[$meta])* $vis $name] ['a ports io] [] [] [] $($body)*
        }
    };
}

/// Declares a node's outputs once: a struct with one owned field per port, each field's doc
/// comment the port's doc. It gets `declare(&mut Ports)` (for [`crate::Node::ports`]) and
/// `write(self, &mut Io)`, which sets every output: an output left out does not compile. See
/// [`inputs!`](crate::inputs) for an example.
#[macro_export]
macro_rules! outputs {
    (
        $(#[$meta:meta])* $vis:vis struct $name:ident {
            $($(#[doc = $doc:literal])* $port:ident : $ty:ty),* $(,)?
        }
    ) => {
        $(#[$meta])*
        $vis struct $name {
            $($(#[doc = $doc])* pub $port: $ty,)*
        }
        impl $name {
            /// Declares these outputs.
            pub fn declare(ports: &mut $crate::Ports) {
                $(ports.output::<$ty>(::core::stringify!($port), ::core::concat!($($doc),*));)*
            }
            /// Sets every output.
            pub fn write(self, io: &mut $crate::Io<'_>) {
                $(io.set(::core::stringify!($port), self.$port);)*
            }
        }
    };
}

/// The muncher behind [`inputs!`](crate::inputs); not for direct use.
#[doc(hidden)]
#[macro_export]
macro_rules! __inputs {
    (@ [$(#[$meta:meta])* $vis:vis $name:ident] [$lt:lifetime $ports:ident $io:ident]
        [$($field:tt)*] [$($decl:tt)*] [$($read:tt)*]) => {
        $(#[$meta])*
        $vis struct $name<$lt> {
            $($field)*
        }
        impl<$lt> $name<$lt> {
            /// Declares these inputs.
            pub fn declare($ports: &mut $crate::Ports) {
                $($decl)*
            }
            /// Takes every input.
            ///
            /// # Errors
            /// A required input not connected, or one holding another type (the graph checker
            /// prevents both).
            pub fn read($io: &$crate::Io<$lt>) -> ::core::result::Result<Self, $crate::NodeError> {
                ::core::result::Result::Ok($name { $($read)* })
            }
        }
    };
    (@ $head:tt [$lt:lifetime $ports:ident $io:ident] [$($field:tt)*] [$($decl:tt)*] [$($read:tt)*]
        $(#[doc = $doc:literal])* $port:ident : Option<$ty:ty> $(, $($rest:tt)*)?) => {
        $crate::__inputs! {
            @ $head [$lt $ports $io]
            [$($field)* $(#[doc = $doc])* pub $port: ::core::option::Option<&$lt $ty>,]
            [$($decl)* $ports.optional_input::<$ty>(::core::stringify!($port), ::core::concat!($($doc),*));]
            [$($read)* $port: $io.optional_input::<$ty>(::core::stringify!($port))?,]
            $($($rest)*)?
        }
    };
    (@ $head:tt [$lt:lifetime $ports:ident $io:ident] [$($field:tt)*] [$($decl:tt)*] [$($read:tt)*]
        $(#[doc = $doc:literal])* $port:ident : $ty:ty $(, $($rest:tt)*)?) => {
        $crate::__inputs! {
            @ $head [$lt $ports $io]
            [$($field)* $(#[doc = $doc])* pub $port: &$lt $ty,]
            [$($decl)* $ports.input::<$ty>(::core::stringify!($port), ::core::concat!($($doc),*));]
            [$($read)* $port: $io.input::<$ty>(::core::stringify!($port))?,]
            $($($rest)*)?
        }
    };
}

#[cfg(test)]
mod tests {
    use crate::{AnyValue, Io, MemoryEnv, NoParams, Node, NodeError, Ports, Registry};
    use std::collections::BTreeMap;

    crate::inputs! {
        /// Two inputs, one optional.
        struct TwoIn {
            /// the first
            /// (two lines)
            a: f64,
            /// the second
            b: Option<String>,
        }
    }
    crate::outputs! {
        struct TwoOut {
            /// a, doubled
            twice: f64,
            /// b or `none`
            label: String,
        }
    }

    struct Two;
    impl Node for Two {
        const KIND: &'static str = "test.two";
        const VERSION: u32 = 1;
        const DOC: &'static str = "A test node.";
        type Params = NoParams;
        fn ports(p: &mut Ports) {
            TwoIn::declare(p);
            TwoOut::declare(p);
        }
        fn run(_: &NoParams, io: &mut Io<'_>) -> Result<(), NodeError> {
            let i = TwoIn::read(io)?;
            TwoOut {
                twice: 2.0 * i.a,
                label: i.b.cloned().unwrap_or_else(|| "none".into()),
            }
            .write(io);
            Ok(())
        }
    }

    #[test]
    fn the_structs_declare_the_ports_in_order_with_their_docs() {
        let mut r = Registry::new();
        r.add::<Two>();
        let k = r.get("test.two").unwrap();
        let names: Vec<_> = k
            .inputs
            .iter()
            .map(|p| (p.name, p.optional, p.doc))
            .collect();
        assert_eq!(
            names,
            [
                ("a", false, "the first (two lines)"),
                ("b", true, "the second")
            ]
        );
        let outs: Vec<_> = k
            .outputs
            .iter()
            .map(|p| (p.name, p.ty.name, p.doc))
            .collect();
        assert_eq!(
            outs,
            [
                ("twice", "f64", "a, doubled"),
                ("label", "String", "b or `none`")
            ]
        );
    }

    #[test]
    fn read_takes_the_inputs_and_write_sets_every_output() {
        let mut r = Registry::new();
        r.add::<Two>();
        let k = r.get("test.two").unwrap();
        let mut inputs = BTreeMap::new();
        inputs.insert("a", AnyValue::new(1.5f64));
        let env = MemoryEnv::default();
        let mut io = Io::new("t", &inputs, &k.outputs, &env);
        Two::run(&NoParams {}, &mut io).unwrap();
        let out = io.into_outputs();
        assert_eq!(out["twice"].downcast_ref::<f64>(), Some(&3.0));
        assert_eq!(
            out["label"].downcast_ref::<String>().map(String::as_str),
            Some("none")
        );
        // A required input left out is an error naming the port.
        let empty = BTreeMap::new();
        let mut io = Io::new("t", &empty, &k.outputs, &env);
        let e = Two::run(&NoParams {}, &mut io).unwrap_err();
        assert!(e.message().contains("`a`"), "{e}");
    }
}
