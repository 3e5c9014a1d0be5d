# framegraphd's configuration (proto/framegraph/config.proto as JSON) and its Cyclone DDS XML.
# The Deployment mounts both in /etc/framegraph/conf/. Edit, `kubectl apply -f`, then restart the
# Deployment (framegraphd reads them at start).
apiVersion: v1
kind: ConfigMap
metadata:
  name: framegraph-config
  labels: {app.kubernetes.io/name: framegraph}
data:
  config.json: |
    {
      "cacheTimeS": 10,
      "frameExpiryS": 0,
      "ros2Interop": true,
      "logLevel": "INFO",
      "sharedMemory": {"enabled": true, "maxFrames": 512, "history": 1024},
      "staticTransforms": [
        {"parent": "map", "child": "dock",
         "translation": {"x": 3.0, "y": -1.5, "z": 0.0},
         "rotation": {"w": 0.7071067811865476, "x": 0.0, "y": 0.0, "z": 0.7071067811865476}}
      ],
      "poseStreams": [
        {"name": "base_in_map", "target": "map", "source": "base_link", "rateHz": 10}
      ]
    }
  # The pod uses the node's network (hostNetwork in deployment.yaml), so this is the LAN config of
  # deploy/cyclonedds/lan.xml: SPDP multicast on the node's interface, reaching robots and hosts
  # on that LAN. For pod networking without multicast, see docs/deploy.md ("Kubernetes").
  cyclonedds.xml: |
    <CycloneDDS xmlns="https://cdds.io/config">
      <Domain id="any">
        <General>
          <Interfaces><NetworkInterface name="${FRAMEGRAPH_DDS_INTERFACE}" multicast="default"/></Interfaces>
          <AllowMulticast>true</AllowMulticast>
        </General>
        <Discovery>
          <ParticipantIndex>auto</ParticipantIndex>
          <MaxAutoParticipantIndex>160</MaxAutoParticipantIndex>
        </Discovery>
      </Domain>
    </CycloneDDS>
