"""MAVLink for the onboard controller: the only package that knows pymavlink.

One job a module:

* ``dialect``: pymavlink's generated MAVLink 2 dialect, imported once;
* ``identity``: who we are on every link (component id, mode flags, HEARTBEAT);
* ``units``: every conversion between MAVLink units and SI;
* ``signing``: MAVLink 2 signing (the stricter check, the key file, the persisted state);
* ``link``: one link over UDP (datagrams in, frames out);
* ``plant``: the plant link's protocol (navigation and battery in, thruster commands out);
* ``ground_station``: the GCS link's protocols (parameters, commands, telemetry, STATUSTEXT).

Everything handed to the controller core is SI; MAVLink units exist only here.
"""
