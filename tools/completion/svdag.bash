# bash completion for svdag. Source it, or install it as
# /usr/share/bash-completion/completions/svdag (cmake --install does).
#
# Commands and options are read from the tool itself (`svdag --help` and
# `svdag COMMAND --help`), so the completion never falls out of step with
# the options a build has; the answers are cached per shell.

_svdag_help_options() { # COMMAND [SUBCOMMAND]: the options its --help names
    local key="$1${2:+_$2}"
    key=${key//-/_}
    local cached="_svdag_cache_$key"
    if [ -z "${!cached+x}" ]; then
        local text
        text=$("${_svdag_tool:-svdag}" "$@" --help 2>/dev/null)
        printf -v "$cached" '%s' "$(grep -oE -- '(^|[[ ,|])--?[a-zA-Z][a-zA-Z0-9-]*' <<<"$text" |
            sed -E 's/^[[ ,|]//' | sort -u | tr '\n' ' ')"
    fi
    printf '%s' "${!cached}"
}

_svdag() {
    local cur=${COMP_WORDS[COMP_CWORD]} prev=${COMP_WORDS[COMP_CWORD - 1]}
    _svdag_tool=${COMP_WORDS[0]}
    if [ "$COMP_CWORD" -eq 1 ]; then
        local commands
        commands=$("$_svdag_tool" --help 2>/dev/null |
            awk '/^commands:/ { on = 1; next } on && /^  [a-z]/ { print $1 } /^$/ { on = 0 }')
        COMPREPLY=($(compgen -W "$commands help --help --version" -- "$cur"))
        return
    fi
    local command=${COMP_WORDS[1]} sub=
    if [ "$command" = help ]; then
        [ "$COMP_CWORD" -eq 2 ] && _svdag_commands_for_help "$cur"
        return
    fi
    if [ "$command" = gpu ]; then
        if [ "$COMP_CWORD" -eq 2 ]; then
            COMPREPLY=($(compgen -W "info decode render" -- "$cur"))
            return
        fi
        sub=${COMP_WORDS[2]}
    fi
    # Values with a fixed set of choices.
    case "$prev" in
    --format)
        case "$command" in
        extract) COMPREPLY=($(compgen -W "xyz xyzrgb bin" -- "$cur")) ;;
        *) COMPREPLY=($(compgen -W "text json" -- "$cur")) ;;
        esac
        return ;;
    --input-format) COMPREPLY=($(compgen -W "vox xyz xyzrgb bin" -- "$cur")); return ;;
    --counters) COMPREPLY=($(compgen -W "per-node per-pointer none" -- "$cur")); return ;;
    --codec) COMPREPLY=($(compgen -W "native legacy-ib fixed-ia raw" -- "$cur")); return ;;
    --metric) COMPREPLY=($(compgen -W "max rms" -- "$cur")); return ;;
    --up) COMPREPLY=($(compgen -W "y z" -- "$cur")); return ;;
    --view) COMPREPLY=($(compgen -W "front back left right top bottom iso" -- "$cur")); return ;;
    --shade) COMPREPLY=($(compgen -W "lambert face flat" -- "$cur")); return ;;
    --parts) COMPREPLY=($(compgen -W "none per-mesh per-material" -- "$cur")); return ;;
    --color-query) COMPREPLY=($(compgen -W "overlap embree" -- "$cur")); return ;;
    --device) COMPREPLY=($(compgen -W "any lavapipe" -- "$cur")); return ;;
    esac
    if [[ $cur == -* ]]; then
        COMPREPLY=($(compgen -W "$(_svdag_help_options "$command" ${sub:+"$sub"})" -- "$cur"))
        return
    fi
    COMPREPLY=($(compgen -f -- "$cur"))
}

_svdag_commands_for_help() {
    COMPREPLY=($(compgen -W "$("$_svdag_tool" --help 2>/dev/null |
        awk '/^commands:/ { on = 1; next } on && /^  [a-z]/ { print $1 } /^$/ { on = 0 }')" -- "$1"))
}

complete -o filenames -F _svdag svdag
