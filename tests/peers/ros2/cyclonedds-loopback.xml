<?xml version="1.0" encoding="UTF-8"?>
<!--
  Cyclone DDS configuration for paracord's ROS 2 test peers: loopback only.

  robot.py, listen.py, publish.py and selftest.py point CYCLONEDDS_URI at
  this file when the variable is not already set, so a test can override it.

  Why each setting (checked by selftest.sh, see README.md beside this file):
  * NetworkInterface name="lo": the peers never use another interface. The
    tests run in a network namespace of their own whose only interface is lo.
  * multicast="true": Cyclone takes lo as unable to multicast unless told
    otherwise (lo has no MULTICAST flag by default). The tests turn lo's
    multicast on and route 224.0.0.0/4 to lo, so participant discovery (SPDP)
    works the standard way, and a ROS 2 or other RTPS participant that only
    discovers by multicast still finds the peers.
  * AllowMulticast "spdp", not "true": multicast is used for participant
    discovery only; endpoint discovery (SEDP) and data go by unicast. With
    "true", Cyclone sends SEDP and data to its multicast group as soon as a
    writer has two or more remote readers, so where multicast is silently
    dropped (tried with an nftables drop of 224.0.0.0/4 inside the test
    namespace) participants found each other through the peer list below but
    never matched endpoints. "spdp" loses nothing on loopback and works with
    or without multicast. (With no 224.0.0.0/4 route at all, or with lo's
    MULTICAST flag off, Linux still delivers the multicast on lo because
    Cyclone sets IP_MULTICAST_IF to it; "true" works there too.)
  * Peers 127.0.0.1 + ParticipantIndex auto: discovery that works with no
    multicast at all. With a peer list Cyclone sends its SPDP announcements
    by unicast to 127.0.0.1 on the well-known metatraffic unicast ports of
    participant indices 0..MaxAutoParticipantIndex (7410 + 2*i on domain 0,
    the RTPS port mapping), and "auto" makes each participant bind the first
    free one of those ports, so every participant can reach every other.
    (Cyclone's default, ParticipantIndex "default", means "none" where
    multicast is usable: a random port no unicast-only peer could guess.)
  * MaxAutoParticipantIndex 31: room for 32 participants in one domain on
    the machine (robots, listeners, publishers and the Rust side).
-->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="lo" multicast="true"/>
      </Interfaces>
      <AllowMulticast>spdp</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>31</MaxAutoParticipantIndex>
      <Peers>
        <Peer address="127.0.0.1"/>
      </Peers>
    </Discovery>
  </Domain>
</CycloneDDS>
