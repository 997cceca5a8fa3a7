<?xml version="1.0" encoding="UTF-8"?>
<!--
  derivlab's DDS Security profile (Cyclone DDS built-in plugins), a fragment added after the
  network profile: CYCLONEDDS_URI=file://.../loopback.xml,file://.../lab-secure.xml. Every
  file comes from DERIVLAB_SECURITY_IDENTITY=DIR/<identity> (derivlab security init DIR);
  DERIVLAB_DDS_SECURITY_PLUGINS overrides the plugins' folder. It never runs alone and pins
  no interface: on the development and CI machines it follows loopback.xml, which pins lo;
  after lab-network.xml it is the real lab's security profile.
-->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain id="any">
    <Security>
      <Authentication>
        <Library path="${DERIVLAB_DDS_SECURITY_PLUGINS:-/usr/lib/x86_64-linux-gnu/libddsc0debian}/libdds_security_auth.so" initFunction="init_authentication" finalizeFunction="finalize_authentication"/>
        <IdentityCA>file:${DERIVLAB_SECURITY_IDENTITY}/../ca/identity_ca.pem</IdentityCA>
        <IdentityCertificate>file:${DERIVLAB_SECURITY_IDENTITY}/cert.pem</IdentityCertificate>
        <PrivateKey>file:${DERIVLAB_SECURITY_IDENTITY}/key.pem</PrivateKey>
      </Authentication>
      <AccessControl>
        <Library path="${DERIVLAB_DDS_SECURITY_PLUGINS:-/usr/lib/x86_64-linux-gnu/libddsc0debian}/libdds_security_ac.so" initFunction="init_access_control" finalizeFunction="finalize_access_control"/>
        <PermissionsCA>file:${DERIVLAB_SECURITY_IDENTITY}/../ca/permissions_ca.pem</PermissionsCA>
        <Governance>file:${DERIVLAB_SECURITY_IDENTITY}/../governance.p7s</Governance>
        <Permissions>file:${DERIVLAB_SECURITY_IDENTITY}/permissions.p7s</Permissions>
      </AccessControl>
      <Cryptographic>
        <Library path="${DERIVLAB_DDS_SECURITY_PLUGINS:-/usr/lib/x86_64-linux-gnu/libddsc0debian}/libdds_security_crypto.so" initFunction="init_crypto" finalizeFunction="finalize_crypto"/>
      </Cryptographic>
    </Security>
  </Domain>
</CycloneDDS>
