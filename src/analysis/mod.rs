//! Analysis: controllability Gramians and eigen-decompositions (paper 1 Sec. III; paper 2 Sec. 4.4).

pub mod gramian;
