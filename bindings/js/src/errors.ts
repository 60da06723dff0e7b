// Error classes of spec section 12, spelled as the conformance protocol's
// tokens (conformance/PROTOCOL.md 4.3), so that an error can be reported
// without a translation table.

export type ErrorClass =
  | "not_svdag"
  | "transfer_damage"
  | "unsupported_version"
  | "unsupported_feature"
  | "unknown_required_section"
  | "truncated"
  | "checksum"
  | "out_of_bounds"
  | "limit_exceeded"
  | "malformed"
  | "bad_pointer"
  | "empty_node"
  | "counter_mismatch"
  | "codec"
  | "unsupported_codec"
  | "metadata";

/** A file that breaks a rule of the spec: its class, the rule id (e.g.
 * "GEOM-022") and, where the rule concerns one item, its absolute byte
 * offset in the file (-1 when there is none). */
export class SvdagError extends Error {
  readonly errorClass: ErrorClass;
  readonly rule: string;
  readonly offset: number;

  constructor(errorClass: ErrorClass, rule: string, message: string, offset = -1) {
    super(`${errorClass} [${rule}]: ${message}${offset >= 0 ? ` (at byte ${offset})` : ""}`);
    this.name = "SvdagError";
    this.errorClass = errorClass;
    this.rule = rule;
    this.offset = offset;
  }
}

/** Throws the error of `rule` when `condition` is false. */
export function check(condition: boolean, errorClass: ErrorClass, rule: string, message: string, offset = -1): asserts condition {
  if (!condition) throw new SvdagError(errorClass, rule, message, offset);
}

/** A query the reader cannot answer yet: a streaming reader lacks the bytes
 * it needs. Not an error of the file. */
export class NotAvailableError extends Error {
  constructor(message: string) {
    super(message);
    this.name = "NotAvailableError";
  }
}
