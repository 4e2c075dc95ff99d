# Latched description of the run.
Header header
string package_version
string scene_file
string scene_yaml   # the effective scene, as YAML
uint64 seed
