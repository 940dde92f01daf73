# appliance/texture (see README.md): targets are added as the module is written.
