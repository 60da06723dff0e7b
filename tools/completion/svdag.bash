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

_svdag_help_choices() { # OPTION COMMAND [SUBCOMMAND]: the values its synopsis lists
    local option=$1
    shift
    "${_svdag_tool:-svdag}" "$@" --help 2>/dev/null |
        grep -oE -- "(^|[[ ])$option [a-z0-9.-]+(\|[a-zA-Z0-9.-]+)+" | head -n 1 |
        sed -E "s/^[[ ]?$option //" | tr '|' '\n' | grep -v '[A-Z]' | tr '\n' ' '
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
    # Values with a fixed set of choices: the synopsis of --help spells
    # them out as `--option a|b|c` (tools/cli_options.c).
    case "$prev" in
    --*)
        local choices
        choices=$(_svdag_help_choices "$prev" "$command" ${sub:+"$sub"})
        if [ -n "$choices" ]; then
            COMPREPLY=($(compgen -W "$choices" -- "$cur"))
            return
        fi ;;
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
