//! Compiling a source in either language: AML directly; AL parsed, checked and lowered onto
//! AML's tree first (`crate::al`), the AL runtime loaded once before the first.

use super::{EvalError, GlobalKind, Interpreter, Lang, Unit};
use crate::diagnostics::Diagnostic;
use crate::syntax;
use crate::value::Value;

impl Interpreter {
    /// [`Interpreter::compile`] (or, with `library`, [`Interpreter::compile_library`]) of a
    /// source in either language. AL is parsed, its names, types and units checked, and
    /// lowered onto AML's tree (the AL runtime is loaded first, once); an AL library is the
    /// procedures and assignments of its blocks.
    pub fn compile_in(&mut self, lang: Lang, name: &str, text: &str, library: bool) -> Result<Unit, Vec<Diagnostic>> {
        if lang == Lang::Aml {
            return self.compile_as(name, text, library);
        }
        let loaded =
            self.global_index.get("AL_MOVE").is_some_and(|&i| self.globals[i as usize].kind == GlobalKind::Subr);
        if !loaded {
            self.eval_source("<AL runtime>", crate::al::RUNTIME).map_err(|err| match err {
                EvalError::Syntax(errors) => errors,
                EvalError::Runtime(error) => vec![error.to_diagnostic(&self.sources)],
            })?;
        }
        let file = self.sources.add(name, text);
        let parsed = crate::al::parse_al(text);
        let mut errors: Vec<Diagnostic> = parsed.errors.iter().map(|e| Diagnostic::syntax(file, e)).collect();
        if !errors.is_empty() {
            // The checker would only repeat them (a procedure that did not parse is unknown).
            return Err(errors);
        }
        let mut context = std::mem::take(&mut self.al_context);
        let reserved = |name: &str| self.reserved_for_al(name);
        let lowered = crate::al::lower::lower(&parsed.stmts, self.arms.max(1), &mut context, &reserved);
        self.al_context = context;
        errors.extend(lowered.errors.iter().map(|e| Diagnostic::al(file, e)));
        if !errors.is_empty() {
            errors.sort_by_key(|d| d.location.map(|l| l.span.start));
            return Err(errors);
        }
        let mut program = lowered.program;
        if library {
            program.stmts = library_of(program.stmts, true);
        }
        self.finish_compile(file, &program, Vec::new())
    }

    /// What a name AL may not define is, if it is one: a system subroutine, a constant (the
    /// robot's joint and sensor names), or a subroutine of the prelude or the AL runtime,
    /// which AL's statements call.
    fn reserved_for_al(&self, name: &str) -> Option<String> {
        let global = &self.globals[*self.global_index.get(name)? as usize];
        match (&global.kind, &global.value) {
            (GlobalKind::Builtin, _) => Some("AML's system subroutine".to_string()),
            (GlobalKind::Constant, _) => Some("a constant: a joint, sensor or group of the robot".to_string()),
            (GlobalKind::Subr, Some(Value::Subr(subr))) => match self.sources.name(subr.file) {
                "<prelude>" => Some("a subroutine of AML's prelude".to_string()),
                "<AL runtime>" => Some("a subroutine of the AL runtime".to_string()),
                _ => None,
            },
            _ => None,
        }
    }
}

/// A program's statements as a library: its `SUBR`s, assignments and declarations (with
/// `blocks`, those of its top-level blocks too, as an AL program is one block).
pub(super) fn library_of(stmts: Vec<syntax::ast::Stmt>, blocks: bool) -> Vec<syntax::ast::Stmt> {
    use crate::syntax::ast::StmtKind;
    let mut kept = Vec::new();
    for stmt in stmts {
        match stmt.kind {
            StmtKind::Subr { .. } | StmtKind::Assign { .. } | StmtKind::Decl { .. } | StmtKind::Error => {
                kept.push(stmt)
            }
            StmtKind::Block(inner) if blocks => kept.extend(library_of(inner, true)),
            _ => {}
        }
    }
    kept
}
