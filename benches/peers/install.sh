# Sourced by the peers' run.sh scripts: `install_if_missing COMMAND PACKAGE` installs Debian's
# PACKAGE with apt-get when COMMAND is not on the PATH (as root, no sudo; one `apt-get update`
# and a retry if the first attempt fails), or exits with the command to run as root.
install_if_missing() {
    local command="$1" package="$2"
    if command -v "$command" >/dev/null 2>&1; then
        return 0
    fi
    if [ "$(id -u)" -ne 0 ]; then
        echo "$package is not installed and this is not root: run 'apt-get install -y $package' as root" >&2
        exit 1
    fi
    echo "== installing $package (apt-get install -y $package)"
    apt-get install -y "$package" || { apt-get update && apt-get install -y "$package"; }
}
